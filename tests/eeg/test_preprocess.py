"""Preprocessing: line-noise removal, bad channels, ICA + ICLabel, validation, bad input."""

from __future__ import annotations

import logging
import shutil

import mne
import numpy as np
import pandas as pd
import pytest

from e2h.eeg.bad_channels import find_bad_channels
from e2h.eeg.ica import apply_ica, fit_ica, label_table
from e2h.eeg.io import find_recordings, keyword_events
from e2h.eeg.line_noise import line_power_db, remove_line_noise
from e2h.eeg.preprocess import _drop_unplaced, _handle_nans, preprocess_recording, save_preprocessed
from e2h.errors import E2HInputError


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
    from e2h.eeg.io import read_recording

    path = find_recordings(synth_dataset["root"], "01")[0]
    rec = read_recording(path, {}, synth_dataset["config"]["vocabulary"]["words"])
    raw = rec.raw.load_data(verbose=False)
    positions = np.array([ch["loc"][:3] for ch in raw.info["chs"]])
    cfg = synth_dataset["config"]["preprocess"]["bad_channels"]
    report = find_bad_channels(raw.get_data(), raw.info["sfreq"], raw.ch_names, positions, cfg)
    truth = {b["name"]: b["kind"] for b in synth_dataset["truth"]["bad_channels"]}
    assert set(truth) <= set(report.bads)
    assert len(set(report.bads) - set(truth)) <= 1
    flat = [n for n, k in truth.items() if k == "flat"]
    assert all(report.bads[n] == "flat" for n in flat)


@pytest.fixture(scope="module")
def cleaned_subject(synth_dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("prep")
    config = synth_dataset["config"]
    fifs, events = [], []
    for path in find_recordings(synth_dataset["root"], "01"):
        run = preprocess_recording(path, config)
        label = run.summary["recording"]
        fif, tsv = out / f"{label}_proc-prep_raw.fif", out / f"{label}_proc-prep_events.tsv"
        save_preprocessed(run, fif, tsv)
        fifs.append(fif)
        events.append(tsv)
    fitted = fit_ica(fifs, config["preprocess"]["ica"], seed=1)
    applied = apply_ica(fifs, events, fitted.ica, (0.5, 50.0), out / "sub-01_clean_raw.fif",
                        out / "sub-01_clean_events.tsv")
    return {"out": out, "fitted": fitted, "applied": applied, "fifs": fifs}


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


def test_cleaning_beats_raw_against_the_truth(cleaned_subject, synth_dataset):
    from e2h.eeg.io import read_recording
    from e2h.eeg.validate import run_metrics, source_matches
    from e2h.synth.bids import clean_truth_raw

    config = synth_dataset["config"]
    truth_dir = synth_dataset["truth_root"] / "sub-01"
    artefacts = pd.read_csv(truth_dir / "sub-01_artefacts.tsv", sep="\t", na_values="n/a")
    patterns = np.load(truth_dir / "sub-01_patterns.npz")
    good = [n for n in patterns["ch_names"]
            if n not in {b["name"] for b in synth_dataset["truth"]["bad_channels"]}]
    path = find_recordings(synth_dataset["root"], "01")[0]
    rec = read_recording(path, {}, config["vocabulary"]["words"])
    raw = rec.raw.load_data(verbose=False)
    clean = mne.io.read_raw_fif(cleaned_subject["out"] / "sub-01_clean_raw.fif", verbose=False)
    cleaned = clean.get_data(start=0, stop=raw.n_times, picks=raw.ch_names) * 1e6
    metrics = run_metrics(raw, cleaned, clean_truth_raw(config, "01", 1, 1, truth_dir),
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


def test_regenerated_truth_equals_saved(synth_dataset):
    from e2h.synth.bids import clean_truth_raw

    truth_dir = synth_dataset["truth_root"] / "sub-01"
    saved = clean_truth_raw(synth_dataset["config"], "01", 2, 1, truth_dir).get_data()
    moved = truth_dir.parent / "elsewhere"
    regenerated = clean_truth_raw(synth_dataset["config"], "01", 2, 1, moved).get_data()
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
        preprocess_recording(path, synth_dataset["config"])
    assert err.value.field == "events.tsv onset" and "truncated" in str(err.value)


def test_corrupt_header(synth_dataset, tmp_path):
    root = _copy(synth_dataset, tmp_path)
    path = find_recordings(root, "01")[0]
    Path_ = type(path.fpath)
    Path_(path.fpath).write_text("this is not a BrainVision header\n")
    with pytest.raises(E2HInputError) as err:
        preprocess_recording(path, synth_dataset["config"])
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
    cfg = {"l_freq": 1.0, "h_freq": 100.0, "max_fit_s": 100, "fit_sfreq": None}
    with pytest.raises(E2HInputError) as err:
        fit_ica(paths, cfg | {"n_components": 2, "method": "picard", "max_iter": 10,
                              "fit_max_samples": 10000,
                              "reject_classes": ["eye blink"], "reject_threshold": 0.9}, 0)
    assert err.value.field == "sfreq" and "run1" in str(err.value.path)


def test_no_half_written_outputs_on_failure(synth_dataset, tmp_path):
    import json
    import subprocess
    import sys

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
