"""Every rule, as Snakemake itself parsed it, is thin and uniform: a log, a benchmark, threads,
resources (mem_mb, runtime) and an existing conda env, and its shell command is ``e2h <stage>``
of the stage its rule file is named after."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from e2h_testing import REPO

# Rules without a job of their own (they only collect targets).
AGGREGATES = {"all"}


@pytest.fixture(scope="module")
def rules(tmp_path_factory):
    from snakemake.api import SnakemakeApi
    from snakemake.settings.types import ConfigSettings, OutputSettings, ResourceSettings

    workdir = tmp_path_factory.mktemp("rules")
    with SnakemakeApi(OutputSettings(quiet={"all"})) as api:
        workflow = api.workflow(resource_settings=ResourceSettings(cores=1),
                                config_settings=ConfigSettings(config={"preset": "tiny"}),
                                snakefile=REPO / "Snakefile", workdir=workdir)
        return [r for r in workflow._workflow.rules if r.name not in AGGREGATES]


def test_every_rule_file_contributes_rules(rules):
    files = {Path(r.snakefile).name for r in rules}
    assert files == {p.name for p in (REPO / "workflow" / "rules").glob("*.smk")} - {"common.smk"}


def test_rules_in_loops_are_seen(rules):
    """The batch rules are defined in a loop (indented): they are checked like the others."""
    names = {r.name for r in rules}
    assert {"import_motion_b000", "import_motion_b001", "retarget_b000", "retarget_b001"} <= names


def test_every_rule_logs_benchmarks_and_declares_resources(rules):
    for rule in rules:
        assert rule.log, f"rule {rule.name} has no log"
        assert rule.benchmark, f"rule {rule.name} has no benchmark"
        assert rule.resources.get("mem_mb") is not None, f"rule {rule.name}: no mem_mb"
        assert rule.resources.get("runtime") is not None, f"rule {rule.name}: no runtime"
        assert rule.resources["_cores"] is not None


def test_every_rule_names_an_existing_conda_env(rules):
    for rule in rules:
        env = rule.conda_env
        assert env, f"rule {rule.name} has no conda env"
        path = (Path(rule.snakefile).parent / str(env)).resolve()
        assert path.is_file(), f"rule {rule.name}: {env} missing"


def test_every_rule_calls_the_command_of_its_stage(rules):
    for rule in rules:
        stage = Path(rule.snakefile).stem
        command = rule.shellcmd or ""
        assert re.match(rf"e2h {stage} [a-z-]+ ", command), (
            f"rule {rule.name} in {stage}.smk runs {command[:50]!r}, not `e2h {stage} ...`")
