"""Decoder metrics: the chance test, vocabulary names by real size, the accuracy table."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from e2h.decode import metrics as M


def _predictions(true: list[str], predicted: list[str], keywords: list[str]) -> pd.DataFrame:
    proba = np.array([[1.0 if k == p else 0.0 for k in keywords] for p in predicted])
    frame = pd.DataFrame(proba, columns=[f"{M.PROBA_PREFIX}{k}" for k in keywords])
    return frame.assign(true=true, predicted=predicted, fold=0)


def test_binomial_p_value_matches_the_exact_tail():
    # P(X >= 8 | n = 10, p = 0.5) = (45 + 10 + 1) / 1024
    assert M.binomial_p_value(8, 10, 0.5) == pytest.approx(56 / 1024)
    assert M.binomial_p_value(0, 10, 0.5) == pytest.approx(1.0)


def test_summarize_tests_against_the_majority_class_when_classes_are_unbalanced():
    keywords = ["a", "b"]
    true = ["a"] * 45 + ["b"] * 15
    always_a = M.summarize(_predictions(true, ["a"] * 60, keywords))
    assert always_a["top1"] == pytest.approx(0.75) and always_a["majority_top1"] == 0.75
    assert always_a["p_top1"] > 0.5  # guessing the commonest class is not decoding
    perfect = M.summarize(_predictions(true, true, keywords))
    assert perfect["p_top1"] < 1e-6


def test_vocab_labels_name_the_real_size_and_tell_equal_sizes_apart():
    assert M.vocab_labels({"6": 6, "24": 24}) == {"6": "6 words", "24": "24 words"}
    assert M.vocab_labels({"6": 2, "24": 2}) == {"6": "2 words, subset6",
                                                 "24": "2 words, all words"}
    assert not M.shows_top3(3) and M.shows_top3(4)


def test_accuracy_table_of_a_two_class_recording_has_no_top3_and_says_two_words():
    scores = pd.DataFrame({"decoder": ["csp", "csp"], "subject": ["001", "001"],
                           "vocab": ["6", "24"], "top1": [0.7, 0.7], "top3": [1.0, 1.0],
                           "n_classes": [2, 2]})
    table = M.accuracy_table(scores)
    assert list(table["row"]) == ["Accuracy@Top-1 (2 words, subset6)",
                                  "Accuracy@Top-1 (2 words, all words)"]
    scores = scores.assign(n_classes=[6, 24])
    rows = list(M.accuracy_table(scores)["row"])
    assert rows == ["Accuracy@Top-1 (6 words)", "Accuracy@Top-3 (6 words)",
                    "Accuracy@Top-1 (24 words)", "Accuracy@Top-3 (24 words)"]
