"""Clip selection (read at DAG build) and the control settings built from a config."""

from __future__ import annotations

from types import SimpleNamespace

from e2h.control.clips import clip_split, control_keywords, policies, render_clip, variation
from e2h.control.settings import (
    DEFAULT_REWARD_SCALES,
    ControlSettings,
    RewardSettings,
    derive_seed,
)
from e2h.settings import from_config
from e2h.vocabulary import VocabularySettings

VOCABULARY = VocabularySettings(words=("run", "jog", "wave", "jump"), subset6=("run", "jog",
                                                                               "wave"),
                                motion={"jog": "run"})
CLIPS = {name: SimpleNamespace(keyword=name.rsplit("_", 1)[0])
         for name in ("run_00", "run_01", "wave_00", "jump_00")}


def test_keywords_are_the_subset_motions_unless_configured():
    assert control_keywords(ControlSettings(), VOCABULARY) == ["run", "wave"]   # jog → run
    assert control_keywords(ControlSettings(keywords=("jump",)), VOCABULARY) == ["jump"]
    assert policies(ControlSettings(), VOCABULARY) == {"multi": ["run", "wave"]}
    assert policies(ControlSettings(per_keyword=True), VOCABULARY) == {"run": ["run"],
                                                                       "wave": ["wave"]}


def test_clip_split_holds_out_eval_variations_or_marks_them_seen():
    train, evaluate, seen = clip_split(ControlSettings(per_keyword=True), VOCABULARY, CLIPS)
    assert train == {"run": ["run_00"], "wave": ["wave_00"]}
    assert evaluate == {"run": ["run_01"], "wave": ["wave_00"]}      # wave has no variation 1
    assert seen == {"run": False, "wave": True}
    assert variation("run_01") == 1 and variation("stand") == 0
    assert render_clip(evaluate["run"], CLIPS, "run") == "run_01"
    # a multi-keyword policy whose evaluation clips lack a keyword renders its training clip
    _, multi, _ = clip_split(ControlSettings(), VOCABULARY, CLIPS)
    assert "wave_00" not in multi["multi"] and render_clip(multi["multi"], CLIPS,
                                                           "wave") == "wave_00"


def test_settings_from_a_partial_config_keep_the_other_defaults():
    config = {"control": {"ppo": {"n_envs": 4, "net_arch": [32, 32]},
                          "rewards": {"scales": {"root": 3.0}}}}
    settings = from_config(ControlSettings, config)
    assert settings.ppo.n_envs == 4 and settings.ppo.net_arch == (32, 32)
    assert settings.ppo.n_steps == 512 and settings.env.ref_horizon == (1, 2, 5)
    # a reward mapping naming some terms keeps the defaults of the others
    assert settings.rewards.scales == DEFAULT_REWARD_SCALES | {"root": 3.0}
    assert RewardSettings().weights["joint_pos"] == 0.30


def test_derived_seeds_are_stable_and_salted():
    assert derive_seed(5, 11) == derive_seed(5, 11)
    assert len({derive_seed(5, 11), derive_seed(5, 13), derive_seed(6, 11)}) == 3
