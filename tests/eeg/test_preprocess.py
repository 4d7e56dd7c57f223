"""Preprocessing: line-noise removal, bad channels, ICA + ICLabel, validation, bad input."""

from __future__ import annotations

import json
import logging
import shutil
import subprocess
import sys
from pathlib import Path

import mne
import numpy as np
import pandas as pd
import pytest

from e2h.eeg.bad_channels import find_bad_channels
from e2h.eeg.clean import clean_subject
from e2h.eeg.ica import fit_ica, label_table
from e2h.eeg.io import find_recordings, keyword_events, read_recording, recording_label
from e2h.eeg.line_noise import line_power_db, remove_line_noise
from e2h.eeg.preprocess import _drop_unplaced, _handle_nans, preprocess_recording, preprocess_run
from e2h.eeg.settings import EEGSettings, ICASettings, PreprocessSettings, ReportSettings
from e2h.eeg.validate import run_metrics, source_matches, validate_subject, validation_table
from e2h.errors import E2HInputError
from e2h.reporting import read_fragment
from e2h.settings import from_config
from e2h.synth.eeg import SynthEEGSpec
from e2h.synth.settings import SynthEEGSettings
from e2h.synth.truth import clean_truth_raw


def _settings(config):
    """(eeg, preprocess, words, synthetic spec) of a validated config."""
    spec = SynthEEGSpec.from_settings(from_config(SynthEEGSettings, config),
                                      config["vocabulary"]["words"], config["seed"])
    return (from_config(EEGSettings, config), from_config(PreprocessSettings, config),
            config["vocabulary"]["words"], spec)


def _noisy_sines(sfreq=250.0, seconds=120.0, n_ch=8, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * sfreq)) / sfreq
    noise = rng.standard_normal((n_ch, t.size)) * 10
    line = 20 * np.sin(2 * np.pi * 50 * t + rng.uniform(0, 6, (n_ch, 1)))
    return noise, noise + line + 5 * np.sin(2 * np.pi * 100 * t)


def test_line_noise_removed_and_signal_kept():
    noise, data = _noisy_sines()
    cleaned = remove_line_noise(data, 250.0, [50.0, 100.0])
    assert line_power_db(data, 250.0, 50.0) - line_power_db(cleaned, 250.0, 50.0) > 20
    assert line_power_db(data, 250.0, 100.0) - line_power_db(cleaned, 250.0, 100.0) > 10
    # away from the line, the data are untouched (30 Hz power within 0.1 dB)
    assert abs(line_power_db(noise, 250.0, 30.0) - line_power_db(cleaned, 250.0, 30.0)) < 0.1


def test_line_noise_matches_mne_spectrum_fit_away_from_edges():
    _, data = _noisy_sines(seconds=60.0)
    ours = remove_line_noise(data, 250.0, [50.0, 100.0], window_s=4.0)
    theirs = mne.filter.notch_filter(data, 250.0, [50.0, 100.0], method="spectrum_fit",
                                     filter_length="4s", verbose=False)
    edge = 8 * 250
    rms = np.sqrt(np.mean((ours - theirs)[:, edge:-edge] ** 2))
    assert rms < 1e-3 * data.std()


def test_bad_channels_found_on_synthetic(synth_dataset):
    path = find_recordings(synth_dataset["root"], "01")[0]
    rec = read_recording(path, EEGSettings(), synth_dataset["config"]["vocabulary"]["words"])
    raw = rec.raw.load_data(verbose=False)
    positions = np.array([ch["loc"][:3] for ch in raw.info["chs"]])
    cfg = from_config(PreprocessSettings, synth_dataset["config"]).bad_channels
    report = find_bad_channels(raw.get_data(), raw.info["sfreq"], raw.ch_names, positions, cfg)
    truth = {b["name"]: b["kind"] for b in synth_dataset["truth"]["bad_channels"]}
    assert set(truth) <= set(report.bads)
    assert len(set(report.bads) - set(truth)) <= 1
    flat = [n for n, k in truth.items() if k == "flat"]
    assert all(report.bads[n] == "flat" for n in flat)


@pytest.fixture(scope="module")
def cleaned_subject(synth_dataset, tmp_path_factory):
    """The subject preprocessed run by run and cleaned, as the eeg rules do."""
    prep, out = tmp_path_factory.mktemp("prep"), tmp_path_factory.mktemp("clean")
    eeg, preprocess, words, _ = _settings(synth_dataset["config"])
    fifs = []
    for path in find_recordings(synth_dataset["root"], "01"):
        stem = prep / f"sub-01_{recording_label(path)}_proc-prep"
        preprocess_run(synth_dataset["root"], "01", recording_label(path), eeg, preprocess,
                       words, Path(f"{stem}_raw.fif"), Path(f"{stem}_events.tsv"),
                       Path(f"{stem}_summary.json"))
        fifs.append(Path(f"{stem}_raw.fif"))
    done = clean_subject("01", fifs, out, preprocess, ReportSettings(), seed=1)
    return {"out": out, "fitted": done.fitted, "applied": done.summary, "fifs": fifs}


def test_clean_outputs_follow_the_contract(cleaned_subject, synth_dataset):
    out = cleaned_subject["out"]
    clean = mne.io.read_raw_fif(out / "sub-01_clean_raw.fif", preload=False, verbose=False)
    events = pd.read_csv(out / "sub-01_clean_events.tsv", sep="\t", dtype={"session": str})
    n_expected = synth_dataset["truth"]["n_trials"]
    assert len(events) == n_expected == cleaned_subject["applied"]["n_trials"]
    assert events["trial_id"].is_unique
    assert set(events["session"]) == {"01", "02"}
    assert (events["onset"] < clean.times[-1]).all()
    assert np.isclose(clean.info["lowpass"], 50.0) and np.isclose(clean.info["highpass"], 0.5)
    labels = cleaned_subject["fitted"].labels
    assert list(labels.columns[:7]) == ["brain", "muscle artifact", "eye blink", "heart beat",
                                        "line noise", "channel noise", "other"]
    np.testing.assert_allclose(labels.iloc[:, :7].sum(axis=1), 1.0, atol=1e-3)
    saved = pd.read_csv(out / "ica_labels.tsv", sep="\t", index_col="component")
    assert saved["excluded"].tolist() == labels["excluded"].tolist()
    assert mne.preprocessing.read_ica(out / "ica.fif", verbose=False).exclude == \
        cleaned_subject["fitted"].ica.exclude
    summary = json.loads((out / "preprocess_summary.json").read_text())
    assert set(summary["bad_channels"]) == {"ses-01_task-silentspeech_run-01",
                                            "ses-02_task-silentspeech_run-01"}
    fragment = read_fragment(out / "report")
    assert fragment["title"] == "Preprocessing"


def test_cleaning_beats_raw_against_the_truth(cleaned_subject, synth_dataset):
    config = synth_dataset["config"]
    spec = _settings(config)[3]
    truth_dir = synth_dataset["truth_root"] / "sub-01"
    artefacts = pd.read_csv(truth_dir / "sub-01_artefacts.tsv", sep="\t", na_values="n/a")
    patterns = np.load(truth_dir / "sub-01_patterns.npz")
    good = [n for n in patterns["ch_names"]
            if n not in {b["name"] for b in synth_dataset["truth"]["bad_channels"]}]
    path = find_recordings(synth_dataset["root"], "01")[0]
    rec = read_recording(path, EEGSettings(), config["vocabulary"]["words"])
    raw = rec.raw.load_data(verbose=False)
    clean = mne.io.read_raw_fif(cleaned_subject["out"] / "sub-01_clean_raw.fif", verbose=False)
    cleaned = clean.get_data(start=0, stop=raw.n_times, picks=raw.ch_names) * 1e6
    metrics = run_metrics(raw, cleaned, clean_truth_raw(spec, "01", 1, 1, truth_dir),
                          artefacts[(artefacts.session == 1) & (artefacts.run == 1)], good,
                          50.0, (0.5, 50.0))
    assert metrics["line_db_before"] - metrics["line_db_after"] >= 20
    assert metrics["corr_after"] > metrics["corr_before"]
    assert metrics["eye_variance_removed"] > 0.6
    topos = {k: patterns[f"artefact_topography_{k}"] for k in
             ("blink", "saccade", "muscle_left", "muscle_right", "cardiac")}
    matches = {m["source"]: m for m in source_matches(
        cleaned_subject["fitted"].ica, cleaned_subject["fitted"].labels, topos,
        list(patterns["ch_names"]))}
    assert matches["blink"]["found"] and matches["blink"]["label"] == "eye blink"


def test_validate_subject_writes_the_result_and_the_table(cleaned_subject, synth_dataset,
                                                          tmp_path):
    eeg, preprocess, _, spec = _settings(synth_dataset["config"])
    result = validate_subject("01", synth_dataset["root"], synth_dataset["truth_root"] / "sub-01",
                              cleaned_subject["out"], eeg, preprocess, spec,
                              tmp_path / "validation.json", tmp_path / "fragment")
    summary = result["summary"]
    assert summary["subject"] == "01" and len(result["runs"]) == 2
    assert summary["line_reduction_db"] >= 20 and summary["corr_after"] > summary["corr_before"]
    assert summary["sources_total"] == 5 and summary["sources_found"] >= 1
    assert json.loads((tmp_path / "validation.json").read_text())["summary"] == summary
    assert read_fragment(tmp_path / "fragment")["title"] == "Preprocessing vs ground truth"
    table = validation_table([tmp_path / "validation.json"], tmp_path / "table.tsv")
    assert list(table.columns[:3]) == ["subject", "line_db_before", "line_db_after"]
    assert pd.read_csv(tmp_path / "table.tsv", sep="\t").shape == table.shape


def test_regenerated_truth_equals_saved(synth_dataset):
    spec = _settings(synth_dataset["config"])[3]
    truth_dir = synth_dataset["truth_root"] / "sub-01"
    saved = clean_truth_raw(spec, "01", 2, 1, truth_dir).get_data()
    moved = truth_dir.parent / "elsewhere"
    regenerated = clean_truth_raw(spec, "01", 2, 1, moved).get_data()
    np.testing.assert_allclose(regenerated, saved, atol=2e-9)


def test_label_table_threshold():
    probs = np.array([[0.05, 0.0, 0.95, 0.0, 0.0, 0.0, 0.0],
                      [0.15, 0.85, 0.0, 0.0, 0.0, 0.0, 0.0],
                      [0.0, 0.0, 0.0, 0.0, 0.95, 0.05, 0.0]])
    table = label_table(probs, ["eye blink", "muscle artifact", "heart beat"], 0.9)
    assert table["excluded"].tolist() == [True, False, False]  # line noise is not rejected
    assert table["reason"].tolist() == ["eye blink", "", ""]


# --- bad input -------------------------------------------------------------------------------


def _copy(synth_dataset, tmp_path):
    root = tmp_path / "bids"
    shutil.copytree(synth_dataset["root"], root)
    return root


def test_truncated_data_file(synth_dataset, tmp_path):
    root = _copy(synth_dataset, tmp_path)
    path = find_recordings(root, "01")[0]
    data = path.copy().update(extension=".eeg").fpath
    size = data.stat().st_size
    with open(data, "r+b") as handle:
        handle.truncate(size // 3 - (size // 3) % (4 * 32))
    with pytest.raises(E2HInputError) as err:
        preprocess_recording(path, *_settings(synth_dataset["config"])[:3])
    assert err.value.field == "events.tsv onset" and "truncated" in str(err.value)


def test_corrupt_header(synth_dataset, tmp_path):
    root = _copy(synth_dataset, tmp_path)
    path = find_recordings(root, "01")[0]
    Path_ = type(path.fpath)
    Path_(path.fpath).write_text("this is not a BrainVision header\n")
    with pytest.raises(E2HInputError) as err:
        preprocess_recording(path, *_settings(synth_dataset["config"])[:3])
    assert err.value.field == "data" and err.value.path == path.fpath


def test_unmapped_trial_types_are_logged(caplog, tmp_path):
    events = pd.DataFrame({"onset": [1.0, 2.0, 3.0], "duration": [0.5] * 3,
                           "trial_type": ["running", "fixation", "sneezing"]})
    with caplog.at_level(logging.WARNING):
        cues = keyword_events(events, {"running": "running"}, ["running"], tmp_path / "e.tsv")
    assert cues["keyword"].tolist() == ["running"]
    assert "sneezing" in caplog.text and "fixation" in caplog.text


def _raw(n_ch=4, sfreq=100.0, seconds=10.0, names=None):
    names = names or ["Fz", "Cz", "Pz", "Oz"][:n_ch]
    info = mne.create_info(names, sfreq, "eeg")
    data = np.random.default_rng(0).standard_normal((len(names), int(sfreq * seconds))) * 1e-5
    return mne.io.RawArray(data, info, verbose=False)


def test_nan_segments_are_annotated_and_zeroed():
    raw = _raw()
    raw._data[:, 200:300] = np.nan
    seconds = _handle_nans(raw)
    assert seconds == pytest.approx(1.0)
    assert not np.isnan(raw.get_data()).any()
    bad = [a for a in raw.annotations if a["description"] == "BAD_nan"]
    assert len(bad) == 1 and bad[0]["onset"] == pytest.approx(2.0)


def test_channels_without_positions_are_dropped():
    raw = _raw(names=["Fz", "Cz", "Pz", "XYZ"])
    raw.set_montage("colin27_1020", on_missing="ignore")
    assert _drop_unplaced(raw) == ["XYZ"]
    assert raw.ch_names == ["Fz", "Cz", "Pz"]


def test_different_sampling_rates_across_runs(tmp_path):
    montage = mne.channels.make_standard_montage("colin27_1020")
    paths = []
    for i, sfreq in enumerate((250.0, 500.0)):
        raw = _raw(sfreq=sfreq)
        raw.set_montage(montage)
        path = tmp_path / f"run{i}_proc-prep_raw.fif"
        raw.save(path, verbose=False)
        paths.append(path)
    cfg = ICASettings(max_fit_s=100, fit_sfreq=None, n_components=2, max_iter=10,
                      fit_max_samples=10000, reject_classes=("eye blink",))
    with pytest.raises(E2HInputError) as err:
        fit_ica(paths, cfg, 0)
    assert err.value.field == "sfreq" and "run1" in str(err.value.path)


def test_no_half_written_outputs_on_failure(synth_dataset, tmp_path):
    root = _copy(synth_dataset, tmp_path)
    path = find_recordings(root, "01")[0]
    path.copy().update(suffix="events", extension=".tsv").fpath.unlink()
    out = tmp_path / "out"
    cfg = json.dumps({k: synth_dataset["config"][k] for k in
                      ("vocabulary", "eeg", "preprocess", "seed")})
    done = subprocess.run([sys.executable, "-m", "e2h.cli", "eeg", "preprocess-run",
                           "--config-json", cfg, "--bids-root", str(root), "--subject", "01",
                           "--recording", "ses-01_task-silentspeech_run-01", "--out-fif",
                           str(out / "r_proc-prep_raw.fif"), "--out-events",
                           str(out / "r_proc-prep_events.tsv"), "--out-summary",
                           str(out / "r_proc-prep_summary.json")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 2
    assert "events.tsv: missing" in done.stderr
    assert not out.exists() or not any(out.iterdir())
