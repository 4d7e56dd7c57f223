"""The layer order of docs/ARCHITECTURE.md holds (import-linter), and the check can fail."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from e2h_testing import REPO

LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"


def _lint(src_root: Path, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(src_root))
    return subprocess.run([str(LINT_IMPORTS), "--no-cache"], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_the_package_keeps_its_layer_contracts():
    done = _lint(REPO / "src", REPO)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
    assert "BROKEN" not in done.stdout


def test_a_reversed_import_breaks_the_layers(tmp_path):
    """The robot (low) importing the closed loop (high) must be reported, naming the import."""
    shutil.copytree(REPO / "src" / "e2h", tmp_path / "src" / "e2h",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / "pyproject.toml", tmp_path / "pyproject.toml")
    victim = tmp_path / "src" / "e2h" / "robot" / "spec.py"
    victim.write_text(victim.read_text() + "\nfrom e2h.closedloop import metrics  # reversed\n")
    done = _lint(tmp_path / "src", tmp_path)
    assert done.returncode != 0
    assert "BROKEN" in done.stdout
    assert "e2h.robot.spec -> e2h.closedloop.metrics" in done.stdout


def test_a_library_module_importing_commands_breaks_the_contract(tmp_path):
    shutil.copytree(REPO / "src" / "e2h", tmp_path / "src" / "e2h",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / "pyproject.toml", tmp_path / "pyproject.toml")
    victim = tmp_path / "src" / "e2h" / "decode" / "metrics.py"
    victim.write_text(victim.read_text() + "\nfrom e2h.decode import commands  # a library\n")
    done = _lint(tmp_path / "src", tmp_path)
    assert done.returncode != 0
    assert "e2h.decode.metrics -> e2h.decode.commands" in done.stdout


def test_dag_build_helpers_stay_light():
    """The Snakefile's imports (e2h.workflow, the clip listings) load no heavy library, so a dry
    run stays fast."""
    code = ("import sys, e2h.workflow, e2h.motion.sources, e2h.control.clips, e2h.paths; "
            "heavy = sorted(m for m in ('torch', 'mne', 'mujoco', 'mlflow', 'stable_baselines3')"
            " if m in sys.modules); print(','.join(heavy))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == ""
