"""The synthetic dataset looks like a real recording to every downstream step."""

from __future__ import annotations

import hashlib
import json

import mne
import numpy as np
import pandas as pd
import pytest
from mne_bids import BIDSPath, read_raw_bids

from e2h.eeg.dataset_report import line_peak_db
from e2h.settings import from_config
from e2h.synth.bids import TASK, synthesize_subject
from e2h.synth.eeg import CLEAN_COMPONENTS, SynthEEGSpec, rng_for
from e2h.synth.plan import SCHEDULE_STREAM, run_plan
from e2h.synth.protocol import schedule_run
from e2h.synth.render import render_run
from e2h.synth.settings import ProtocolSettings, SynthEEGSettings
from e2h.synth.subject import build_subject_model
from e2h.synth.truth import clean_truth_raw
from e2h.vocabulary import VocabularySettings
from e2h_testing import tiny_config


def _spec(config) -> SynthEEGSpec:
    return SynthEEGSpec.from_settings(from_config(SynthEEGSettings, config),
                                      config["vocabulary"]["words"], config["seed"])


def _synthesize(config, root):
    return synthesize_subject(from_config(SynthEEGSettings, config),
                              from_config(VocabularySettings, config), config["seed"], "01",
                              root, root / "derivatives" / "synth")


def _bids_path(root, session=1, run=1):
    return BIDSPath(subject="01", session=f"{session:02d}", task=TASK, run=f"{run:02d}",
                    datatype="eeg", root=root)


def _raw(synth_dataset, session=1):
    return read_raw_bids(_bids_path(synth_dataset["root"], session), verbose="ERROR").load_data()


def _median_psd(raw, fmax):
    spectrum = raw.compute_psd(fmax=fmax, n_fft=int(4 * raw.info["sfreq"]), verbose=False)
    psd, freqs = spectrum.get_data(return_freqs=True)
    return freqs, np.median(psd, axis=0), psd


def test_read_raw_bids_round_trip(synth_dataset):
    cfg = synth_dataset["config"]["synth"]["eeg"]
    raw = _raw(synth_dataset)
    assert len(raw.ch_names) == cfg["n_channels"]
    assert raw.info["sfreq"] == cfg["sfreq"]
    assert raw.info["line_freq"] == cfg["line_freq"]
    montage = raw.get_montage()
    assert montage is not None
    positions = np.array(list(montage.get_positions()["ch_pos"].values()))
    assert np.isfinite(positions).all() and len(positions) == cfg["n_channels"]
    # amplitudes in a realistic EEG range (V): tens of µV, not volts or nanovolts
    median_std = np.median(raw.get_data().std(axis=1))
    assert 5e-6 < median_std < 200e-6
    events = pd.read_csv(_bids_path(synth_dataset["root"]).copy().update(
        suffix="events", extension=".tsv").fpath, sep="\t")
    assert len(raw.annotations) == len(events)
    np.testing.assert_allclose(raw.annotations.onset, events["onset"], atol=1 / raw.info["sfreq"])


def test_line_noise_peak_present(synth_dataset):
    raw = _raw(synth_dataset)
    freqs, median, _ = _median_psd(raw, 120)
    assert line_peak_db(freqs, median, 50.0) > 10.0
    assert line_peak_db(freqs, median, 100.0) > 3.0


def test_line_noise_peak_absent_without_line_component(synth_dataset):
    """The same check fails on the artefact-free copy, so the test above can fail."""
    clean = next(synth_dataset["truth_root"].rglob("*desc-clean_eeg.fif"))
    raw = mne.io.read_raw_fif(clean, preload=True, verbose=False)
    freqs, median, _ = _median_psd(raw, 120)
    assert line_peak_db(freqs, median, 50.0) < 3.0


def _loglog_slope(freqs, psd, lo=2.0, hi=40.0, exclude=(7.0, 14.0)):
    keep = (freqs >= lo) & (freqs <= hi) & ~((freqs >= exclude[0]) & (freqs <= exclude[1]))
    keep &= np.abs(freqs - 50) > 2
    return np.polyfit(np.log10(freqs[keep]), np.log10(psd[keep]), 1)[0]


def test_spectrum_is_one_over_f_like(synth_dataset):
    raw = _raw(synth_dataset)
    freqs, median, _ = _median_psd(raw, 60)
    slope = _loglog_slope(freqs, median)
    assert -3.0 < slope < -0.7, slope
    # an alpha peak above the 1/f trend in the posterior-dominated median
    alpha = median[(freqs >= 8.5) & (freqs <= 12)].max()
    flank = np.median(median[(freqs >= 14) & (freqs <= 16)])
    assert alpha > 1.5 * flank


def test_blinks_are_frontal(synth_dataset):
    truth_root = synth_dataset["truth_root"]
    raw = _raw(synth_dataset).filter(0.5, 15.0, verbose=False)
    artefacts = pd.read_csv(truth_root / "sub-01" / "sub-01_artefacts.tsv", sep="\t")
    blinks = artefacts[(artefacts["type"] == "blink") & (artefacts["session"] == 1)]
    assert len(blinks) > 10
    sfreq = raw.info["sfreq"]
    data = raw.get_data()
    peaks = [data[:, int((t + 0.1) * sfreq)] - data[:, int((t - 0.05) * sfreq)]
             for t in blinks["onset"] if t > 0.1 and t + 0.2 < raw.times[-1]]
    blink_map = np.abs(np.mean(peaks, axis=0))
    pos = np.array([ch["loc"][:3] for ch in raw.info["chs"]])
    truth = json.loads((truth_root / "sub-01" / "sub-01_truth.json").read_text())
    good = ~np.isin(raw.ch_names, [b["name"] for b in truth["bad_channels"]])
    frontal = good & (pos[:, 1] > 0.06)
    posterior = good & (pos[:, 1] < -0.04)
    assert blink_map[frontal].mean() > 4 * blink_map[posterior].mean()
    assert blink_map[frontal].mean() > 50e-6  # tens of µV after filtering


def test_events_follow_the_protocol(synth_dataset):
    config = synth_dataset["config"]
    proto = config["synth"]["eeg"]["protocol"]
    all_cues = []
    for session in (1, 2):
        path = _bids_path(synth_dataset["root"], session).copy().update(suffix="events",
                                                                          extension=".tsv")
        events = pd.read_csv(path.fpath, sep="\t", na_values="n/a")
        assert events.iloc[0]["trial_type"] == "baseline"
        assert events.iloc[0]["onset"] == 0 and events.iloc[0]["duration"] == proto["baseline_s"]
        rows = events.iloc[1:].reset_index(drop=True)
        fixations, cues = rows.iloc[0::2], rows.iloc[1::2]
        assert (fixations["trial_type"] == "fixation").all()
        assert cues["trial_type"].isin(config["vocabulary"]["words"]).all()
        np.testing.assert_allclose(cues["onset"].to_numpy() - fixations["onset"].to_numpy(),
                                   proto["fixation_s"], atol=1e-3)
        np.testing.assert_allclose(cues["duration"], proto["cue_s"])
        np.testing.assert_allclose(cues["speech_onset"] - cues["onset"], proto["cue_s"],
                                   atol=1e-3)
        speech_end = (cues["speech_onset"] + cues["speech_duration"]).to_numpy()
        iti = fixations["onset"].to_numpy()[1:] - speech_end[:-1]
        lo, hi = proto["iti_s"]
        assert (iti >= lo - 0.01).all() and (iti <= hi + 0.01).all()
        assert iti.std() > 0.05  # jittered
        all_cues.append(cues)
    counts = pd.concat(all_cues)["trial_type"].value_counts()
    assert set(counts.index) == set(config["vocabulary"]["words"])
    assert (counts == config["synth"]["eeg"]["n_repetitions"]).all()


def test_schedule_is_on_the_sample_grid():
    rng = np.random.default_rng(0)
    events, duration = schedule_run(["a", "b", "c"], ProtocolSettings(), rng, with_baseline=True,
                                    sfreq=250.0)
    samples = events["onset"].to_numpy() * 250.0
    np.testing.assert_allclose(samples, np.round(samples), atol=1e-6)


def _digest(root):
    h = hashlib.sha256()
    for f in sorted(root.rglob("*")):
        if f.is_file() and f.suffix in {".eeg", ".vhdr", ".vmrk", ".tsv", ".json"}:
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def test_same_seed_same_data_other_seed_other_data(tmp_path):
    cfg = tiny_config(n_repetitions=3, n_channels=16, save_clean=False)
    digests = []
    for name, seed in (("a", 7), ("b", 7), ("c", 8)):
        cfg = dict(cfg, seed=seed)
        root = tmp_path / name
        _synthesize(cfg, root)
        digests.append(_digest(root / "sub-01"))
    assert digests[0] == digests[1]
    assert digests[0] != digests[2]


def test_clean_copy_is_regenerable_from_the_seed(synth_dataset, tmp_path):
    config = synth_dataset["config"]
    spec = _spec(config)
    model = build_subject_model(spec, "01", 1)
    session, run, keywords = run_plan(spec, 1)[0]
    events, duration = schedule_run(keywords, spec.protocol,
                                    rng_for(spec.seed, 1, session, run, SCHEDULE_STREAM),
                                    with_baseline=True, sfreq=spec.sfreq)
    clean = render_run(model, events, duration, session, run, CLEAN_COMPONENTS).clean()
    saved = next(synth_dataset["truth_root"].rglob("*ses-01*desc-clean_eeg.fif"))
    stored = mne.io.read_raw_fif(saved, preload=True, verbose=False).get_data() * 1e6
    np.testing.assert_allclose(stored, clean, atol=1e-3, rtol=1e-5)
    # clean_truth_raw regenerates the same numbers when the saved copy is absent
    regenerated = clean_truth_raw(spec, "01", session, run, tmp_path).get_data() * 1e6
    np.testing.assert_allclose(regenerated, clean, atol=1e-4, rtol=1e-6)


def test_bad_channels_are_bad(synth_dataset):
    raw = _raw(synth_dataset)
    truth = synth_dataset["truth"]
    std = raw.get_data().std(axis=1)
    median = np.median(std)
    kinds = {b["name"]: b["kind"] for b in truth["bad_channels"]}
    assert "noisy" in kinds.values() and "flat" in kinds.values()
    for name, kind in kinds.items():
        ratio = std[raw.ch_names.index(name)] / median
        assert ratio > 3 if kind == "noisy" else ratio < 0.05


def test_muscle_bursts_are_temporal_and_high_frequency(synth_dataset):
    raw = _raw(synth_dataset)
    truth_dir = synth_dataset["truth_root"] / "sub-01"
    artefacts = pd.read_csv(truth_dir / "sub-01_artefacts.tsv", sep="\t")
    patterns = np.load(truth_dir / "sub-01_patterns.npz")
    hf = raw.copy().filter(25, 45, verbose=False).get_data()  # 20-100 Hz EMG, below the mains
    sfreq = raw.info["sfreq"]
    bad = np.isin(raw.ch_names, [b["name"] for b in synth_dataset["truth"]["bad_channels"]])
    for side in ("left", "right"):
        bursts = artefacts[artefacts["type"].isin([f"muscle_{side}", "muscle_both"])
                           & (artefacts["session"] == 1)]
        assert len(bursts) >= 2
        mask = np.zeros(hf.shape[1], bool)
        for onset, dur in zip(bursts["onset"], bursts["duration"], strict=True):
            mask[int(onset * sfreq):int((onset + dur) * sfreq)] = True
        topo = patterns[f"artefact_topography_muscle_{side}"]
        near = np.argsort(-np.where(bad, -1, topo))[:3]
        far = (topo < 0.05) & ~bad
        ratio = hf[:, mask].std(axis=1) / hf[:, ~mask].std(axis=1)
        assert ratio[near].min() > 1.5, (side, ratio[near])
        assert np.median(ratio[far]) < 1.15
        pos = np.array([ch["loc"][:3] for ch in raw.info["chs"]])
        assert np.all(np.abs(pos[near, 0]) > 0.05)  # lateral (temporal) sites


@pytest.mark.parametrize(("snr_db", "low", "high"), [(-5.0, 0.9, 1.01), (-40.0, 0.0, 0.4)])
def test_oracle_tracks_snr(tmp_path, snr_db, low, high):
    """The oracle reaches the ceiling at high SNR and falls to chance at very low SNR."""
    cfg = tiny_config(n_repetitions=6, save_clean=False,
                      signal={"snr_db_range": [snr_db, snr_db]})
    truth = _synthesize(cfg, tmp_path)
    assert low <= truth["oracle"]["vocab6"]["top1"] <= high
    assert truth["oracle"]["vocab24"]["n_classes"] == 24
    assert truth["oracle"]["vocab6"]["n_classes"] == 6


def test_subjects_differ_in_snr():
    spec = _spec(tiny_config(n_channels=16))
    snrs = {build_subject_model(spec, f"{i:02d}", i).snr_db for i in (1, 2, 3)}
    assert len(snrs) == 3
    lo, hi = spec.signal.snr_db_range
    assert all(lo <= s <= hi for s in snrs)
