"""What the feedback-aware strategy knows: the decoder's temperature, the robot's measured
rejection likelihoods, and what they change in an episode."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from loop_words import MOTION_OF, TIMING, WORDS

from e2h.closedloop.calibration import (
    decoder_temperature,
    fit_temperature,
    mean_nll,
    robot_ceiling,
    robot_reject_likelihoods,
    tempered,
)
from e2h.closedloop.episode import run_episode
from e2h.closedloop.executions import EXECUTION_COLUMNS, ExecutionTable
from e2h.closedloop.metrics import summarize
from e2h.closedloop.settings import FeedbackAwareSettings
from e2h.closedloop.strategies import FeedbackAwareStrategy, NaiveStrategy, make_strategy
from e2h.closedloop.trials import TrialSampler


def test_tempering_keeps_the_ranking_and_flattens():
    p = np.array([0.7, 0.2, 0.1])
    flat = tempered(p, 4.0)
    assert flat.sum() == pytest.approx(1.0)
    assert list(np.argsort(flat)) == list(np.argsort(p))
    assert flat.max() < p.max()
    assert tempered(p, 1.0) == pytest.approx(p)


def test_the_fitted_temperature_undoes_over_confidence():
    rng = np.random.default_rng(0)
    n, k = 4000, 4
    logits = rng.normal(0.0, 1.0, (n, k))
    calibrated = np.exp(logits) / np.exp(logits).sum(1, keepdims=True)
    truth = np.array([rng.choice(k, p=row) for row in calibrated])
    sharpened = tempered(calibrated, 0.25)   # a network four times too sure of itself
    temperature = fit_temperature(sharpened, truth)
    assert temperature == pytest.approx(4.0, rel=0.15)
    assert mean_nll(sharpened, truth, temperature) < mean_nll(sharpened, truth, 1.0)
    assert fit_temperature(np.empty((0, k)), np.empty(0, int)) == 1.0


def test_decoder_temperature_reads_out_of_fold_predictions(tmp_path):
    rng = np.random.default_rng(1)
    truth = rng.integers(0, 3, 300)
    # right 50 % of the time, but always 98 % sure
    predicted = np.where(rng.random(300) < 0.5, truth, (truth + 1) % 3)
    proba = np.full((300, 3), 0.01)
    proba[np.arange(300), predicted] = 0.98
    table = pd.DataFrame(proba, columns=[f"p_{w}" for w in WORDS])
    table.insert(0, "true", [WORDS[i] for i in truth])
    table.to_csv(tmp_path / "predictions.tsv", sep="\t", index=False)
    assert decoder_temperature(tmp_path / "predictions.tsv") > 2.0


def executions(rows: list[tuple[str, bool, str]]) -> ExecutionTable:
    frame = pd.DataFrame([{c: 0 for c in EXECUTION_COLUMNS}
                          | {"controller": "kinematic", "keyword": k, "clip": f"{k}_{i}",
                             "fell": fell, "judged": judged, "executed_s": 3.0,
                             "file": f"{k}_{i}.npz"}
                          for i, (k, fell, judged) in enumerate(rows)])
    return ExecutionTable(frame, {k: 0.2 for k, _, _ in rows}, "kinematic")


def test_reject_likelihoods_count_falls_and_wrong_motions_under_a_uniform_prior():
    table = executions([("running", False, "running"), ("running", False, "running"),
                        ("jumping", True, "jumping"), ("jumping", False, "walking")])
    reject = robot_reject_likelihoods(table, WORDS, MOTION_OF)
    assert reject[0] == pytest.approx(1 / 4)     # 0 of 2 failed
    assert reject[1] == pytest.approx(3 / 4)     # a fall and a wrong motion
    assert reject[2] > 0.999                     # no clip: acting on it never works
    # running can be shown, jumping (a fall, a wrong motion) and walking (no clip) cannot
    assert robot_ceiling(table, WORDS, MOTION_OF) == pytest.approx(1 / 3)
    assert robot_ceiling(table, ["running"], MOTION_OF) == 1.0


def test_make_strategy_takes_measured_weights_and_the_temperature():
    measured = FeedbackAwareSettings()
    strategy = make_strategy("feedback_aware", measured, measured_reject=[0.25, 0.5, 0.75],
                             temperature=3.0)
    assert strategy.reject_weight == (0.25, 0.5, 0.75)
    assert strategy.temperature == 3.0
    with pytest.raises(ValueError, match="measured"):
        make_strategy("feedback_aware", measured)
    fixed = make_strategy("feedback_aware", FeedbackAwareSettings(reject_weight=0.1,
                                                                  calibrate=False),
                          measured_reject=[0.25, 0.5, 0.75], temperature=3.0)
    assert (fixed.reject_weight, fixed.temperature) == (0.1, 1.0)
    with pytest.raises(ValueError, match="3 entries for 2"):
        FeedbackAwareStrategy(reject_weight=(0.2, 0.3, 0.4)).choose([np.array([0.5, 0.5])], [])


def test_a_calibrated_strategy_escapes_a_confident_confusion():
    """The subject's running trials look like walking to an over-confident decoder (the
    Conformer's sub-01 in the default run). Raw evidence grows walking's lead faster than
    rejections cut it; calibrated evidence and the robot's measured reliability do not."""
    confused = np.tile([0.04, 0.02, 0.94], (20, 1))      # intent running, decoded walking
    robot = executions([(w, False, w) for w in WORDS for _ in range(2)])
    reject = robot_reject_likelihoods(robot, WORDS, MOTION_OF)

    def episode(strategy):
        rng = np.random.default_rng(0)
        sampler = TrialSampler(confused, np.array([f"t{i}" for i in range(20)]), rng)
        return run_episode("running", WORDS, MOTION_OF, sampler, strategy, robot, TIMING,
                           120.0, rng)

    raw = episode(FeedbackAwareStrategy(reject_weight=0.1))
    assert not raw.success and {a.decoded for a in raw.attempts} == {"walking"}
    assert not episode(NaiveStrategy()).success
    calibrated = episode(FeedbackAwareStrategy(reject_weight=tuple(reject), temperature=5.0))
    assert calibrated.success
    assert [a.decoded for a in calibrated.attempts][-1] == "running"
    assert len(calibrated.attempts) <= 4


def test_repeated_trials_are_counted():
    proba = np.tile([0.1, 0.1, 0.8], (2, 1))           # two trials, always wrong
    robot = executions([(w, False, w) for w in WORDS])
    rng = np.random.default_rng(0)
    sampler = TrialSampler(proba, np.array(["a", "b"]), rng)
    result = run_episode("running", WORDS, MOTION_OF, sampler, NaiveStrategy(), robot,
                         TIMING, 60.0, rng)
    n = len(result.attempts)
    assert n > 2
    assert summarize([result])["repeated_trial_share"] == pytest.approx((n - 2) / n)
