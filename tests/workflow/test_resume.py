"""Resume: a run killed mid-way (SIGTERM, then SIGKILL of its process group, as a crashed node
would leave it), then re-run: nothing completed is recomputed, no MLflow run is duplicated, and
no half-written or temporary file remains."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from e2h_testing import REPO, snakemake

# The motion library of the tiny preset: synthesize_motion, then import_motion_b000 and _b001
# (3 CPU-light jobs, run one at a time).
CLIPS = ("battle_00", "cowboy_00", "dancing_00", "jumping_00", "running_00", "walking_00")
TARGETS = [f"results/motion/library/{clip}.npz" for clip in CLIPS]
JOBS = {"synthesize_motion", "import_motion_b000", "import_motion_b001"}
FINISHED = re.compile(r"Finished jobid: \d+ \(Rule: (\S+)\)")
# e2h.io_utils.atomic_path / atomic_dir: ".{stem}.{8 random chars}{suffix}" beside the output
TEMPORARY = re.compile(r"^\.[^/]+\.[a-z0-9_]{8}(\.[A-Za-z0-9]+)*$")


def _start(workdir: Path, log: Path) -> subprocess.Popen:
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
           "MPLBACKEND": "Agg"}
    env.pop("MLFLOW_TRACKING_URI", None)
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "Snakefile"),
           "--directory", str(workdir), "--cores", "1", *TARGETS, "--config", "preset=tiny"]
    with open(log, "w") as out:
        return subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True)


def _kill_after(process: subprocess.Popen, log: Path, n_finished: int) -> list[str]:
    """Wait until ``n_finished`` jobs finished, then SIGTERM snakemake and, 3 s later, SIGKILL
    its whole process group (the running job included). The rules of the finished jobs."""
    deadline = time.time() + 900
    while len(FINISHED.findall(log.read_text())) < n_finished:
        assert process.poll() is None, log.read_text()[-3000:]
        assert time.time() < deadline, "the first jobs did not finish in 15 min"
        time.sleep(0.2)
    process.send_signal(signal.SIGTERM)
    try:
        process.wait(timeout=3)
    except subprocess.TimeoutExpired:
        pass
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    process.wait(timeout=60)
    return FINISHED.findall(log.read_text())


def _outputs(workdir: Path) -> dict[str, int]:
    return {str(p.relative_to(workdir)): p.stat().st_mtime_ns
            for root in ("results", "resources") for p in (workdir / root).rglob("*")
            if p.is_file() and "mlartifacts" not in p.parts and not p.name.startswith("mlflow.db")}


def _job_outputs(rule: str) -> list[str]:
    """The files the tiny preset's job ``rule`` (synthesize_motion, import_motion_bNNN) writes,
    relative to the workdir."""
    from e2h.config import load_config
    from e2h.motion.sources import clip_batches
    from e2h.paths import WorkflowPaths
    from e2h.settings import from_config
    from e2h.synth.motion import clip_names
    from e2h.synth.settings import MotionSynthSettings
    from e2h.vocabulary import VocabularySettings

    config = load_config(overrides={"preset": "tiny"})
    paths = WorkflowPaths.from_config(config)
    clips = sorted(clip_names(from_config(MotionSynthSettings, config),
                              from_config(VocabularySettings, config)))
    assert clips == list(CLIPS)
    if rule == "synthesize_motion":
        return [str(paths.synth_motion_dir / f"{c}.npz") for c in clips]
    batch = rule.rsplit("_", 1)[1]
    return [str(paths.motion_library_clip(c))
            for c in clip_batches(clips, config["motion"]["batch_size"])[batch]]


@pytest.mark.slow
def test_killed_run_resumes_without_recomputing_or_duplicating(tmp_path):
    from e2h.tracking import PARENT_TAG, RUN_KEY_TAG, find_runs

    started = time.time()
    first_log = tmp_path / "first.log"
    finished = _kill_after(_start(tmp_path, first_log), first_log, n_finished=1)
    assert finished[0] == "synthesize_motion" and len(finished) in (1, 2), finished
    assert not all((tmp_path / t).exists() for t in TARGETS)
    before = _outputs(tmp_path)

    # a crash leaves the working directory locked; the user unlocks it and runs again
    unlocked = snakemake(tmp_path, *TARGETS, "--unlock", "--config", "preset=tiny")
    assert unlocked.returncode == 0, unlocked.stderr[-2000:]
    done = snakemake(tmp_path, *TARGETS, "--config", "preset=tiny")
    output = done.stdout + done.stderr
    assert done.returncode == 0, output[-3000:]
    rerun = FINISHED.findall(output)

    # every job ran exactly once over the two invocations: none finished before was redone
    jobs = Counter(finished + rerun)
    assert set(jobs) == JOBS, jobs
    assert set(jobs.values()) == {1}, jobs
    after = _outputs(tmp_path)
    completed = [path for rule in finished for path in _job_outputs(rule)]
    assert completed and all(path in before for path in completed)
    assert {path: after[path] for path in completed} == {path: before[path] for path in completed}

    # no temporary sibling of an atomic write, no snakemake incomplete marker
    leftovers = [str(p.relative_to(tmp_path)) for root in ("results", "resources")
                 for p in (tmp_path / root).rglob(".*") if TEMPORARY.match(p.name)]
    assert leftovers == []
    incomplete = tmp_path / ".snakemake" / "incomplete"
    assert not incomplete.exists() or not any(incomplete.iterdir())

    # one active MLflow run per key; the re-run's under its own parent
    config = {"results_dir": str(tmp_path / "results")}
    runs = [r for r in find_runs(config) if RUN_KEY_TAG in r.data.tags]
    keys = Counter(r.data.tags[RUN_KEY_TAG] for r in runs)
    assert keys and set(keys.values()) == {1}, keys
    assert sorted(keys) == ["import_motion/batch-b000", "import_motion/batch-b001",
                            "synthesize_motion"]
    parents = {r.data.tags.get(PARENT_TAG) for r in runs}
    assert None not in parents and len(parents) == 2
    print(f"resume test: {time.time() - started:.0f} s; first run finished {finished}")


_SIGTERMED = """
import os, signal, sys, time
from pathlib import Path
from e2h import cli
from e2h.io_utils import atomic_path
signal.signal(signal.SIGTERM, cli._exit_on_sigterm)  # what cli.main installs
with atomic_path(Path(sys.argv[1])) as tmp:
    tmp.write_text("half")
    print(tmp, flush=True)
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(30)
"""


def test_a_sigterm_mid_write_leaves_no_file(tmp_path):
    """scancel (and a user's kill) send SIGTERM: the command exits 143 through SystemExit, so
    the atomic writer removes its temporary file and the output is never half there."""
    out = tmp_path / "table.tsv"
    done = subprocess.run([sys.executable, "-c", _SIGTERMED, str(out)], capture_output=True,
                          text=True, timeout=60)
    temporary = Path(done.stdout.strip())
    assert done.returncode == 143, done.stderr[-2000:]
    assert temporary.parent == tmp_path and TEMPORARY.match(temporary.name)
    assert list(tmp_path.iterdir()) == []
