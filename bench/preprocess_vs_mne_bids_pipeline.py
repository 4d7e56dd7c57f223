"""Our preprocessing against MNE-BIDS-Pipeline: same synthetic subject, same machine, same run.

Run by hand (MNE-BIDS-Pipeline lives in its own venv so its pins do not touch ours)::

    python3 -m venv bench/.venv-mbp
    bench/.venv-mbp/bin/pip install mne-bids-pipeline==1.10.1 mne==1.13.2 mne-bids==0.20.0 \
        "mne-icalabel[onnx]==0.10.0" python-picard==0.8.2 onnxruntime==1.32.0
    ./e2h-env python bench/preprocess_vs_mne_bids_pipeline.py [--preset default]

Settings made equivalent: 0.5–50 Hz band-pass; mains removal by multitaper sinusoid regression
(MNE-BIDS-Pipeline: ``notch_extra_kws={"method": "spectrum_fit", "filter_length": "4s"}`` at
50/100 Hz; ours: the same method re-implemented); average reference; picard extended infomax
with 30 components fitted on a 1–100 Hz copy decimated to about the same number of samples;
ICLabel removing eye blink / muscle / heart components above 0.9. Differences that remain:
MNE-BIDS-Pipeline detects bad channels for MEG only (so none here), and it fits the ICA on
cue-locked epochs rather than on the continuous data. Each tool runs as separate processes;
wall time and peak RSS (max over its processes) come from ``/usr/bin/time``-style rusage. The
physical floor is one read of the raw data (mne-bids, all runs). Artefact metrics are those of
``e2h.eeg.validate`` against the ground truth, for both outputs.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MBP_PYTHON = REPO / "bench" / ".venv-mbp" / "bin" / "python"


def timed(cmd: list[str], env: dict | None = None) -> tuple[float, float]:
    """Wall seconds and peak RSS (MB, from /usr/bin/time) of one command run to completion."""
    started = time.perf_counter()
    done = subprocess.run(["/usr/bin/time", "-f", "%M", *cmd], capture_output=True, text=True,
                          env=env)
    wall = time.perf_counter() - started
    if done.returncode:
        raise RuntimeError(f"{cmd[:4]} failed:\n{done.stderr[-3000:]}")
    return wall, int(done.stderr.strip().splitlines()[-1]) / 1024


def make_subject(preset: str, root: Path) -> dict:
    from e2h.config import load_config
    from e2h.settings import from_config
    from e2h.synth.bids import synthesize_subject, write_dataset_files
    from e2h.synth.settings import SynthEEGSettings
    from e2h.vocabulary import VocabularySettings

    config = load_config(overrides={"preset": preset})
    eeg, vocabulary = from_config(SynthEEGSettings, config), from_config(VocabularySettings, config)
    truth_root = root / "derivatives" / "synth"
    synthesize_subject(eeg, vocabulary, config["seed"], "01", root, truth_root)
    write_dataset_files(eeg, vocabulary, root, truth_root, ["01"])
    return config


MBP_CONFIG = """
bids_root = {root!r}
deriv_root = {deriv!r}
subjects = ["01"]
sessions = "all"
task = "silentspeech"
ch_types = ["eeg"]
data_type = "eeg"
eeg_reference = "average"
l_freq = 0.5
h_freq = 50.0
notch_freq = [50.0, 100.0]
notch_extra_kws = {{"method": "spectrum_fit", "filter_length": "4s"}}
spatial_filter = "ica"
ica_algorithm = "picard-extended_infomax"
ica_l_freq = 1.0
ica_h_freq = 100.0
ica_n_components = 30
ica_decim = {decim}
ica_reject = None
ica_use_ecg_detection = False
ica_use_eog_detection = False
ica_use_icalabel = True
ica_icalabel_include = ["brain", "line noise", "channel noise", "other"]
ica_exclusion_thresholds = {{"eye blink": 0.9, "muscle artifact": 0.9, "heart beat": 0.9}}
conditions = {conditions!r}
epochs_tmin = -0.2
epochs_tmax = 2.0
baseline = None
reject = None
run_source_estimation = False
n_jobs = 1
"""

MBP_STEPS = ",".join(["init", "preprocessing/_01_data_quality",
                      "preprocessing/_04_frequency_filter", "preprocessing/_06a1_fit_ica",
                      "preprocessing/_06a2_find_ica_artifacts", "preprocessing/_07_make_epochs",
                      "preprocessing/_08a_apply_ica"])

READ_ONCE = """
import sys
from mne_bids import find_matching_paths, read_raw_bids
for p in find_matching_paths(sys.argv[1], subjects="01", datatypes="eeg", suffixes="eeg",
                             extensions=".vhdr"):
    read_raw_bids(p, verbose="ERROR").load_data(verbose=False)
"""


def run_ours(config: dict, root: Path, work: Path) -> tuple[float, float, Path]:
    from e2h.workflow import recordings

    env = dict(os.environ, MLFLOW_TRACKING_URI=f"sqlite:///{work / 'mlflow.db'}")
    cfg = json.dumps({k: config[k] for k in ("seed", "vocabulary", "eeg", "preprocess",
                                             "report", "tracking")})
    e2h = [sys.executable, "-m", "e2h.cli", "eeg"]
    eeg_dir = work / "ours"
    wall, peak, fifs = 0.0, 0.0, []
    for label in recordings(config, "01"):
        stem = eeg_dir / "runs" / f"sub-01_{label}_proc-prep"
        w, p = timed(e2h + ["preprocess-run", "--config-json", cfg, "--bids-root", str(root),
                            "--subject", "01", "--recording", label,
                            "--out-fif", f"{stem}_raw.fif", "--out-events", f"{stem}_events.tsv",
                            "--out-summary", f"{stem}_summary.json"], env)
        wall, peak = wall + w, max(peak, p)
        fifs.append(f"{stem}_raw.fif")
    w, p = timed(e2h + ["clean-subject", "--config-json", cfg, "--subject", "01", "--runs",
                        *fifs, "--out-dir", str(eeg_dir)], env)
    return wall + w, max(peak, p), eeg_dir


def run_mbp(config: dict, root: Path, work: Path) -> tuple[float, float, Path]:
    deriv = work / "mbp"
    n_trials = json.loads((root / "derivatives" / "synth" / "sub-01" / "sub-01_truth.json")
                          .read_text())["n_trials"]
    epoch_samples = n_trials * 2.2 * config["synth"]["eeg"]["sfreq"]  # its ICA fits on epochs
    decim = max(1, round(epoch_samples / config["preprocess"]["ica"]["fit_max_samples"]))
    cfg_file = work / "mbp_config.py"
    cfg_file.write_text(MBP_CONFIG.format(root=str(root), deriv=str(deriv), decim=decim,
                                          conditions=list(config["vocabulary"]["words"])))
    mbp = MBP_PYTHON.parent / "mne_bids_pipeline"
    wall, peak = timed([str(mbp), f"--config={cfg_file}", f"--steps={MBP_STEPS}"])
    return wall, peak, deriv


def metrics(config: dict, root: Path, cleaned_runs: dict) -> dict:
    """Artefact metrics of ``cleaned_runs`` (label -> (n_ch, n) µV in recorded channel order)."""
    import numpy as np
    import pandas as pd

    from e2h.eeg.io import find_recordings, read_recording
    from e2h.eeg.settings import EEGSettings
    from e2h.eeg.validate import run_metrics
    from e2h.settings import from_config
    from e2h.synth.eeg import SynthEEGSpec
    from e2h.synth.settings import SynthEEGSettings
    from e2h.synth.truth import clean_truth_raw

    spec = SynthEEGSpec.from_settings(from_config(SynthEEGSettings, config),
                                      config["vocabulary"]["words"], config["seed"])
    truth_dir = root / "derivatives" / "synth" / "sub-01"
    truth = json.loads((truth_dir / "sub-01_truth.json").read_text())
    artefacts = pd.read_csv(truth_dir / "sub-01_artefacts.tsv", sep="\t", na_values="n/a")
    good = [n for n in np.load(truth_dir / "sub-01_patterns.npz")["ch_names"]
            if n not in {b["name"] for b in truth["bad_channels"]}]
    rows = []
    for path in find_recordings(root, "01"):
        rec = read_recording(path, EEGSettings(), config["vocabulary"]["words"])
        raw = rec.raw.load_data(verbose=False)
        session, run = int(path.session), int(path.run)
        cleaned = cleaned_runs[(session, run)](raw.ch_names, raw.n_times)
        rows.append(run_metrics(raw, cleaned, clean_truth_raw(spec, "01", session, run, truth_dir),
                                artefacts[(artefacts.session == session)
                                          & (artefacts.run == run)], good, 50.0, (0.5, 50.0)))
    table = pd.DataFrame(rows).mean(numeric_only=True)
    table["line_reduction_db"] = table["line_db_before"] - table["line_db_after"]
    return table.to_dict()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="default")
    parser.add_argument("--work", type=Path, default=None)
    args = parser.parse_args()
    if not MBP_PYTHON.is_file():
        sys.exit(f"install MNE-BIDS-Pipeline first (see {__file__} docstring)")
    import mne

    work = args.work or Path(tempfile.mkdtemp(prefix="bench-prep-"))
    root = work / "bids"
    config = make_subject(args.preset, root)
    floor_wall, floor_peak = timed([sys.executable, "-c", READ_ONCE, str(root)])
    ours_wall, ours_peak, ours_dir = run_ours(config, root, work)
    mbp_wall, mbp_peak, mbp_dir = run_mbp(config, root, work)

    clean = mne.io.read_raw_fif(ours_dir / "sub-01_clean_raw.fif", verbose=False)
    offsets, start = {}, 0
    for path in sorted((ours_dir / "runs").glob("*_proc-prep_summary.json")):
        summary = json.loads(path.read_text())
        ses, run = summary["recording"].split("_")[0], summary["recording"].split("_")[-1]
        offsets[(int(ses[4:]), int(run[4:]))] = start
        start += int(round(summary["duration_s"] * summary["sfreq"]))

    def ours_run(key):
        return lambda names, n: clean.get_data(picks=names, start=offsets[key],
                                               stop=offsets[key] + n) * 1e6

    def mbp_run(key):
        session, run = key
        fif = next(mbp_dir.rglob(f"*ses-{session:02d}*run-{run:02d}*_proc-clean_raw.fif"))

        def get(names, n):
            raw = mne.io.read_raw_fif(fif, preload=True, verbose=False)
            return raw.get_data(picks=names)[:, :n] * 1e6
        return get

    ours_m = metrics(config, root, {k: ours_run(k) for k in offsets})
    mbp_m = metrics(config, root, {k: mbp_run(k) for k in offsets})
    columns = ["wall_s", "peak_rss_mb", "line_db_after", "line_reduction_db",
               "eye_variance_removed", "corr_before", "corr_after"]
    print(f"subject: {args.preset} preset, {config['synth']['eeg']['n_channels']} ch, "
          f"{config['synth']['eeg']['sfreq']:g} Hz, {len(offsets)} runs; work dir {work}")
    print("tool\t" + "\t".join(columns))
    print(f"floor (read once)\t{floor_wall:.1f}\t{floor_peak:.0f}" + "\t" * 5)
    for name, wall, peak, m in (("e2h", ours_wall, ours_peak, ours_m),
                                ("mne-bids-pipeline", mbp_wall, mbp_peak, mbp_m)):
        print(f"{name}\t{wall:.1f}\t{peak:.0f}\t" + "\t".join(f"{m[c]:.3f}" for c in columns[2:]))
    print(f"speed-up e2h vs mne-bids-pipeline: {mbp_wall / ours_wall:.2f}x; "
          f"e2h / floor: {ours_wall / floor_wall:.1f}x")


if __name__ == "__main__":
    main()
