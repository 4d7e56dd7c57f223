"""The covariance tokeniser's input (whitening with a noise floor, filter seeds) and the
small-data training rules (batches per epoch, early stopping only on enough trials)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from e2h.decode import train as T
from e2h.decode.neural import batch_size_for
from e2h.decode.scalers import CovarianceWhitener
from e2h.decode.settings import DecoderSettings, TrainSettings
from e2h.settings import from_config


def _spd(rng, n, rank=None):
    a = rng.standard_normal((n, rank or n))
    return a @ a.T / (rank or n)


def _cosine(a, b):
    return abs(a @ b) / (np.linalg.norm(a) * np.linalg.norm(b))


def test_null_directions_whiten_to_one_not_to_noise():
    """Average reference makes the data rank-deficient: with the floor added to the trials as
    well as to the reference, the direction no trial has power in whitens to 1 (neutral), so
    it is neither the smallest nor the largest eigenvalue the filters are seeded on."""
    rng = np.random.default_rng(0)
    n = 6
    centre = np.eye(n) - 1.0 / n  # average reference: the all-ones direction is null
    rest = np.stack([centre @ _spd(rng, n) @ centre for _ in range(8)])
    task = np.stack([centre @ (_spd(rng, n) + 0.5 * np.eye(n)) @ centre for _ in range(8)])
    stacked = np.stack([task, rest], axis=1)[:, :, None]  # (trials, 2, 1 band, n, n)
    whitener = CovarianceWhitener(shrinkage=0.01).fit(stacked)
    white = whitener.transform(stacked)[0, 0]
    ones = np.ones(n) / np.sqrt(n)
    w_ones = whitener.inverse_sqrt_[0] @ ones  # where the null direction goes
    assert (ones @ white @ ones) == pytest.approx(1.0, abs=1e-3)
    for filt in whitener.task_filters(2):
        assert _cosine(filt, w_ones) < 0.1


def test_task_filters_find_power_the_task_adds_and_power_it_suppresses():
    rng = np.random.default_rng(1)
    n = 8
    mixing = rng.standard_normal((n, n))
    rest = mixing @ mixing.T
    up, down = mixing[:, 2], mixing[:, 5]  # one source grows, another desynchronises
    task = rest + 3.0 * np.outer(up, up) - 0.8 * np.outer(down, down)
    stacked = np.broadcast_to(np.stack([task, rest])[None, :, None], (4, 2, 2, n, n))
    whitener = CovarianceWhitener(shrinkage=0.0).fit(stacked)
    top, bottom = whitener.task_filters(2) @ whitener.inverse_sqrt_[0]  # in channel space
    assert _cosine(top, np.linalg.solve(rest, up)) > 0.99
    assert _cosine(bottom, np.linalg.solve(rest, down)) > 0.99


def test_class_filters_find_what_separates_the_classes():
    """Both classes desynchronise the same source against the baseline (label-free seeds
    find it), but only one source's power differs between the classes: the class seeds."""
    rng = np.random.default_rng(2)
    n = 8
    mixing = rng.standard_normal((n, n))
    rest = mixing @ mixing.T
    common, differs = mixing[:, 0], mixing[:, 3]
    base = rest - 0.9 * np.outer(common, common)
    classes = [base + 2.0 * np.outer(differs, differs), base]
    y = np.arange(8) % 2
    window = np.stack([classes[k] for k in y])[:, None]
    stacked = np.stack([window, np.broadcast_to(rest, window.shape)], axis=1)
    whitener = CovarianceWhitener(shrinkage=0.0).fit(stacked, y)
    seed = whitener.class_filters(1)[0] @ whitener.inverse_sqrt_[0]
    assert _cosine(seed, np.linalg.solve(base, differs)) > 0.99
    mixed = whitener.initial_filters(4, "mixed")
    assert mixed.shape == (4, n)
    assert np.allclose(mixed[:2], whitener.task_filters(2))
    # Without labels every init is the label-free one.
    unlabelled = CovarianceWhitener(shrinkage=0.0).fit(stacked)
    assert np.allclose(unlabelled.initial_filters(4, "mixed"), unlabelled.task_filters(4))
    with pytest.raises(ValueError, match="filter init"):
        whitener.initial_filters(4, "csp")


def test_batches_shrink_so_small_data_gets_several_steps_per_epoch():
    settings = DecoderSettings(train=TrainSettings(batch_size=32, min_batches_per_epoch=4))
    assert batch_size_for(31, settings) == 8
    assert batch_size_for(204, settings) == 32
    assert batch_size_for(5, settings) == 2  # BatchNorm's floor
    one = DecoderSettings(train=TrainSettings(batch_size=32, min_batches_per_epoch=1))
    assert batch_size_for(31, one) == 31 and batch_size_for(204, one) == 32


@pytest.mark.parametrize("min_val_trials, stops_early", [(0, True), (1000, False)])
def test_early_stopping_only_on_enough_validation_trials(easy_features, easy_subject,
                                                         min_val_trials, stops_early):
    cfg = easy_subject["config"]
    base = from_config(DecoderSettings, cfg)
    settings = dataclasses.replace(base, train=dataclasses.replace(
        base.train, epochs=3, patience=1, min_val_trials=min_val_trials))
    result = T.run_cross_validation(easy_features, "conformer", "6", settings,
                                    subset6=cfg["vocabulary"]["subset6"], seed=cfg["seed"])
    has_val = any(key.startswith("val_loss") for key in result.metric_history)
    assert has_val == stops_early
    if not stops_early:
        assert result.best_epochs == [3] * len(result.best_epochs)
