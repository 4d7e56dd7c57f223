"""Fixtures of the decoder tests: an easy synthetic subject and its features."""

from __future__ import annotations

import pytest
import torch

from e2h.config import load_config
from e2h.decode.features import build_features
from e2h.decode.settings import FeatureSettings
from e2h.eeg.settings import EEGSettings
from e2h.settings import from_config
from e2h.synth.bids import synthesize_subject, write_dataset_files
from e2h.synth.settings import SynthEEGSettings
from e2h.vocabulary import VocabularySettings
from eeg_standin import standin_clean

torch.set_num_threads(1)


@pytest.fixture(scope="session")
def easy_subject(tmp_path_factory):
    """One tiny-preset subject at SNR -15 dB (two sessions, 10 repetitions), raw + events."""
    config = load_config(overrides={
        "preset": "tiny",
        "synth": {"eeg": {"n_sessions": 2, "n_repetitions": 10,
                          "signal": {"snr_db_range": [-15.0, -15.0]}}}})
    root = tmp_path_factory.mktemp("easy") / "bids"
    truth_root = root / "derivatives" / "synth"
    eeg, vocabulary = from_config(SynthEEGSettings, config), from_config(VocabularySettings, config)
    truth = synthesize_subject(eeg, vocabulary, config["seed"], "01", root, truth_root)
    write_dataset_files(eeg, vocabulary, root, truth_root, ["01"])
    raw, events = standin_clean(root, "01", from_config(EEGSettings, config), vocabulary.words)
    return {"config": config, "raw": raw, "events": events, "truth": truth}


@pytest.fixture(scope="session")
def easy_features(easy_subject):
    cfg = easy_subject["config"]
    return build_features(easy_subject["raw"], easy_subject["events"],
                          from_config(FeatureSettings, cfg), cfg["vocabulary"]["words"])
