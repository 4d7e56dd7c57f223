"""The generator: same seed → same clips; the CLI refuses unknown text naming the LM file."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import torch

from e2h.motion.generate.lm import LMTraining, lm_state
from e2h.motion.generate.tokenizer import TokenizerTraining, tokenizer_state
from e2h.motion.settings import GenerateSettings, LMSettings, TokenizerSettings

WORDS = ["running", "jumping", "dancing", "battle", "cowboy", "walking"]
GEN_OPTIONS = GenerateSettings(temperature=1.0, top_k=10, min_tokens=2, max_tokens=20)


def test_same_seed_same_clips(models):
    generator = models["generator"]
    first = generator.generate("a person is jumping", 2, seed=11, options=GEN_OPTIONS)
    again = generator.generate("a person is jumping", 2, seed=11, options=GEN_OPTIONS)
    other = generator.generate("a person is jumping", 2, seed=12, options=GEN_OPTIONS)
    assert len(first) == 2
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    assert any(a.shape != b.shape or not np.array_equal(a, b)
               for a, b in zip(first, other, strict=True))
    for joints in first:
        assert joints.shape[1:] == (24, 3) and len(joints) % 4 == 0
        assert 2 * 4 <= len(joints) <= 20 * 4 and np.isfinite(joints).all()


def test_generate_motion_cli_refuses_unknown_text(models, tmp_path):
    tok, lm = tmp_path / "tokenizer.pt", tmp_path / "lm.pt"
    torch.save(tokenizer_state(models["tokenizer"],
                               TokenizerTraining.from_settings(TokenizerSettings()))
               | {"normalizer": models["normalizer"].state()}, tok)
    torch.save(lm_state(models["lm"], models["vocab"],
                        LMTraining.from_settings(LMSettings())), lm)
    config = json.dumps({"seed": 1, "vocabulary": {"words": ["running", "walking"],
                                                   "subset6": ["running", "walking"]}})
    done = subprocess.run([sys.executable, "-m", "e2h.cli", "motion", "generate", "--config-json",
                           config, "--tokenizer", str(tok), "--lm", str(lm), "--out-dir",
                           str(tmp_path / "gen"), "--text", "a person is flying"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 2, done.stderr[-2000:]
    errors = [ln for ln in done.stderr.splitlines() if "error:" in ln]
    assert errors == [f"e2h motion generate: error: {lm}: text: 'a person is flying' matches no "
                      f"motion keyword (vocabulary: {', '.join(WORDS)})"]
    assert not (tmp_path / "gen").exists()
