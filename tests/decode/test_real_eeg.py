"""Real motor EEG that a good decoder must get right: EEGBCI both fists vs both feet.

``../shared/data/eegbci_feet_bids`` (45 executed trials; MNE's CSP + LDA example scores 0.956
on it, its SOURCE.md). The cleaning here is the band-pass stand-in (``eeg_standin``: no ICA),
the features and decoders are the pipeline's with the default preset's decoder settings and the
README's motor-imagery window. Before the covariance tokeniser's noise floor and two-ended
filter seeds (and the small-data training rules), the Conformer stayed at chance (0.51) on
this recording while CSP reached 0.98.
"""

from __future__ import annotations

import pytest

from e2h.config import load_config
from e2h.decode.features import build_features
from e2h.decode.metrics import summarize
from e2h.decode.settings import DecoderSettings, FeatureSettings
from e2h.decode.train import run_cross_validation
from e2h.eeg.settings import EEGSettings
from e2h.settings import from_config
from e2h_testing import SHARED_DATA
from eeg_standin import standin_clean

FEET_ROOT = SHARED_DATA / "eegbci_feet_bids"
WORDS = ["both_fists", "both_feet"]
MOTOR_FEATURES = {"tmin": 0.5, "tmax": 2.5, "fmin": 7.0, "fmax": 30.0, "n_bands": 8,
                  "baseline": [-1.0, 0.0]}


@pytest.fixture(scope="module")
def feet_features():
    if not (FEET_ROOT / "dataset_description.json").is_file():
        pytest.skip(f"real EEG not available at {FEET_ROOT}")
    config = load_config(overrides={
        "vocabulary": {"words": WORDS, "subset6": WORDS},
        "features": MOTOR_FEATURES,
        "decoder": {"csp": {"band": [7.0, 30.0]}}})
    eeg = EEGSettings(keyword_map={w: w for w in WORDS}, montage=None)
    raw, events = standin_clean(FEET_ROOT, "001", eeg, WORDS)
    features = build_features(raw, events, from_config(FeatureSettings, config), WORDS)
    return config, features


@pytest.mark.realdata
@pytest.mark.parametrize("decoder", ["csp", "conformer"])
def test_hands_vs_feet_is_decoded(feet_features, decoder):
    config, features = feet_features
    assert len(features.y) == 45
    result = run_cross_validation(features, decoder, "24", from_config(DecoderSettings, config),
                                  subset6=WORDS, seed=config["seed"])
    summary = summarize(result.predictions)
    assert summary["top1"] >= 0.8, summary
    assert summary["p_top1"] < 1e-4
