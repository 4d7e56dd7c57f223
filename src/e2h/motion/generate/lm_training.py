"""Training the motion language model (:mod:`e2h.motion.generate.lm`) on (keyword, code
sequences) pairs: each step draws clips, one code sequence (tokenizer phase offset) and one
templated description of the clip's keyword."""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from e2h.io_utils import write_json
from e2h.motion.dataset import (
    balanced_draw,
    generator_clips,
    keyword_groups,
    load_training_set,
    training_keywords,
)
from e2h.motion.generate.codes import code_sequences, load_tokenizer
from e2h.motion.generate.lm import LMSizes, LMTraining, MotionLM, lm_state, training_sequence
from e2h.motion.generate.vocabulary import PAD, MotionVocabulary, descriptions
from e2h.motion.models import Progress, TrainedModel, progress_logger, save_torch
from e2h.motion.settings import LMSettings

log = logging.getLogger(__name__)


def train_lm(pairs: Sequence[tuple[str, Sequence[Sequence[int]]]], vocab: MotionVocabulary,
             sizes: LMSizes, training: LMTraining, seed: int,
             progress: Progress | None = None
             ) -> tuple[MotionLM, dict[str, list[float]]]:
    """Train on (keyword, [code sequences]) pairs; each step draws clips (a keyword uniformly,
    then one of its clips), one code sequence (tokenizer phase offset) and one templated
    description of the clip's keyword.

    Returns the model (eval mode) and the loss history (one entry per 10 steps).
    """
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    texts = {k: descriptions(k) for k in {k for k, _ in pairs}}
    model = MotionLM(sizes)
    optimiser = torch.optim.AdamW(model.parameters(), lr=training.lr,
                                  weight_decay=training.weight_decay)
    warmup = max(1, training.steps // 20)
    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimiser, lambda s: min(1.0, (s + 1) / warmup)
        * 0.5 * (1 + math.cos(math.pi * s / training.steps)))
    history: dict[str, list[float]] = {"loss": [], "accuracy": []}
    run_loss = run_acc = 0.0
    groups = keyword_groups([k for k, _ in pairs])
    model.train()
    start = time.perf_counter()
    for step in range(training.steps):
        batch = []
        for k in balanced_draw(groups, training.batch_size, rng):
            keyword, variants = pairs[k]
            codes = variants[rng.integers(0, len(variants))]
            text = texts[keyword][rng.integers(0, len(texts[keyword]))]
            codes = codes[: sizes.max_len - len(vocab.encode_text(text)) - 1]
            batch.append(training_sequence(vocab.encode_text(text), codes, vocab))
        length = max(len(s) for s, _ in batch)
        tokens = torch.full((len(batch), length), PAD, dtype=torch.long)
        targets = torch.full((len(batch), length), -100, dtype=torch.long)
        for i, (s, t) in enumerate(batch):
            tokens[i, : len(s)] = torch.tensor(s)
            targets[i, : len(t)] = torch.tensor(t)
        logits = model(tokens)
        loss = F.cross_entropy(logits.reshape(-1, sizes.vocab_size), targets.reshape(-1),
                               ignore_index=-100)
        optimiser.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        optimiser.step()
        schedule.step()
        with torch.no_grad():
            valid = targets != -100
            run_acc += float((logits.argmax(-1)[valid] == targets[valid]).float().mean())
        run_loss += float(loss.detach())
        if (step + 1) % 10 == 0:
            history["loss"].append(run_loss / 10)
            history["accuracy"].append(run_acc / 10)
            run_loss = run_acc = 0.0
            if progress:
                progress(step + 1, {"loss": history["loss"][-1],
                                    "accuracy": history["accuracy"][-1],
                                    "elapsed_s": time.perf_counter() - start})
    model.eval()
    return model, history


def train_lm_files(training_set: Path, tokenizer_path: Path, keywords: Sequence[str],
                   settings: LMSettings, seed: int, out: Path, summary_path: Path,
                   synthetic: str = "fill") -> TrainedModel:
    """Train the LM on the code sequences of a training-set file's generator clips
    (:func:`e2h.motion.dataset.generator_clips` with ``synthetic``; encoded by the tokenizer of
    ``tokenizer_path``); write the model file ``out`` (LM + vocabulary) and its summary json.

    Args:
        keywords: the generation keywords (the clips' other keywords are appended).
    """
    clips = generator_clips(load_training_set(training_set), synthetic)
    tokenizer, normalizer = load_tokenizer(tokenizer_path)
    start = time.perf_counter()
    pairs = [(c.keyword, code_sequences(tokenizer, normalizer, c.joints)) for c in clips]
    vocab = MotionVocabulary.build(training_keywords(keywords, clips), tokenizer.sizes.n_codes)
    sizes = LMSizes.from_settings(settings, vocab.size)
    training = LMTraining.from_settings(settings)
    model, history = train_lm(pairs, vocab, sizes, training, seed, progress_logger("lm"))
    seconds = time.perf_counter() - start
    save_torch(out, lm_state(model, vocab, training))
    lengths = [len(s[0]) for _, s in pairs]
    summary = {"sizes": sizes.__dict__, "training": training.__dict__, "train_seconds": seconds,
               "n_pairs": len(pairs), "vocab_words": len(vocab.words),
               "codes_per_clip_mean": float(np.mean(lengths)),
               "final": {k: v[-1] for k, v in history.items() if v}}
    write_json(summary_path, summary)
    log.info("lm: %s", summary)
    return TrainedModel(sizes, training, summary, history, seconds)
