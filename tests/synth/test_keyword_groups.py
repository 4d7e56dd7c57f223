"""Confusable keywords: groups of words share part of their synthetic pattern."""

from __future__ import annotations

import numpy as np
import pytest

from e2h.config import ConfigError
from e2h.settings import from_config
from e2h.synth.bids import synthesize_subject
from e2h.synth.eeg import SynthEEGSpec
from e2h.synth.settings import SynthEEGSettings
from e2h.synth.subject import build_subject_model, keyword_group_index
from e2h.vocabulary import VocabularySettings
from e2h_testing import tiny_config


def _model(**signal):
    config = tiny_config(n_channels=16, signal=signal)
    spec = SynthEEGSpec.from_settings(from_config(SynthEEGSettings, config),
                                      config["vocabulary"]["words"], config["seed"])
    return build_subject_model(spec, "01", 1)


def _mean_correlation(model, same_group: bool) -> float:
    """Mean correlation of the band topographies of two keywords in the same / different
    groups (over every band and pair)."""
    topos, groups = model.band_topos, model.keyword_groups
    values = []
    for i in range(len(groups)):
        for j in range(i + 1, len(groups)):
            if groups[i] < 0 or groups[j] < 0 or (groups[i] == groups[j]) != same_group:
                continue
            values += [np.corrcoef(topos[i, b], topos[j, b])[0, 1]
                       for b in range(topos.shape[1])]
    return float(np.mean(values))


def test_zero_shared_fraction_changes_nothing():
    plain = _model(shared_fraction=0.0, keyword_groups={})
    grouped = _model(shared_fraction=0.0)
    for name in ("band_topos", "band_amps", "evoked_topos", "evoked_waveforms"):
        np.testing.assert_array_equal(getattr(plain, name), getattr(grouped, name))
    assert plain.snr_db == grouped.snr_db


def test_words_of_a_group_share_their_pattern():
    independent = _model(shared_fraction=0.0)
    half = _model(shared_fraction=0.5)
    same = _model(shared_fraction=1.0)
    # Within a group the topographies correlate more than across groups, by about s (the
    # across-group value is that of 3 random group draws, not 0: the sources are neighbours).
    gap = {name: _mean_correlation(m, True) - _mean_correlation(m, False)
           for name, m in (("independent", independent), ("half", half), ("same", same))}
    assert abs(gap["independent"]) < 0.1
    assert gap["half"] > 0.2
    assert gap["same"] > gap["half"] + 0.2
    assert _mean_correlation(same, True) > 0.999
    # The rest of the subject (SNR, noise sources, bad channels) is untouched by the fraction.
    assert half.snr_db == independent.snr_db
    np.testing.assert_array_equal(half.bg_leadfield, independent.bg_leadfield)
    assert half.bad_channels == independent.bad_channels


def test_group_index_ignores_other_words_and_rejects_a_word_in_two_groups():
    index = keyword_group_index(["a", "b", "c"], {"g1": ["a", "zz"], "g2": ["c"]})
    assert index.tolist() == [0, -1, 1]
    with pytest.raises(ConfigError, match=r"synth.eeg.signal.keyword_groups: 'a' is in two"):
        keyword_group_index(["a", "b"], {"g1": ["a"], "g2": ["a", "b"]})


def test_shared_patterns_lower_the_oracle_of_the_full_vocabulary(tmp_path):
    """At a high SNR the oracle separates 24 independent words; when the words of a group
    share their whole pattern it can only tell the groups apart (3 groups of 6–10 words)."""
    results = {}
    for shared in (0.0, 1.0):
        config = tiny_config(n_repetitions=3, save_clean=False, n_channels=16,
                             signal={"snr_db_range": [-5.0, -5.0], "shared_fraction": shared})
        root = tmp_path / f"shared{shared}"
        truth = synthesize_subject(from_config(SynthEEGSettings, config),
                                   from_config(VocabularySettings, config), config["seed"],
                                   "01", root, root / "derivatives" / "synth")
        results[shared] = truth["oracle"]["vocab24"]["top1"]
        assert truth["keyword_groups"]["running"] == "locomotion"
        assert truth["shared_fraction"] == shared
    assert results[0.0] > 0.8
    assert results[1.0] < 0.3
