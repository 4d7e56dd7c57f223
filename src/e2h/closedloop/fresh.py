"""Fresh trials for the closed loop of a synthetic subject (``e2h closedloop fresh``), at every
adaptation level.

A recorded trial pool repeats itself and cannot change; the paper's subjects think each attempt
anew and "adjust their mental focus" after a failure. For a synthetic subject the loop can do
both: every attempt's trial is *new*, drawn from the subject's own generator (the same subject
model, session ``closedloop.fresh.session``, in runs numbered from ``FRESH_RUN`` so no random
stream of the recorded dataset is reused), with all its artefacts and bad channels, cleaned with
the subject's fitted preprocessing (the offline spatial map applied causally,
:mod:`e2h.eeg.online`) and decoded by each closed-loop decoder's final model
(:mod:`e2h.decode.online`). Adaptation raises the subject's SNR: the keyword pattern's amplitude
times 10^(level/20) at level ``level`` dB; the episodes move up one step per failed attempt, up
to the cap (:func:`adaptation_levels` lists the levels any configured step reaches).

Output per vocabulary: a predictions table like the decoders' (``decoder``, ``level_db``,
``trial_id``, ``true``, ``p_<keyword>``) that :class:`e2h.closedloop.trials.TrialPool` reads.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Mapping, Sequence
from pathlib import Path

import mne
import numpy as np
import pandas as pd
import torch

from e2h.closedloop.adaptation import adaptation_levels
from e2h.closedloop.settings import AdaptationSettings, FreshTrialsSettings
from e2h.decode.feature_set import FeatureSet
from e2h.decode.features import build_features
from e2h.decode.metrics import PROBA_PREFIX
from e2h.decode.online import TrialDecoder
from e2h.decode.settings import DecoderSettings, FeatureSettings
from e2h.eeg.online import subject_preprocessor
from e2h.io_utils import atomic_path
from e2h.synth.eeg import SubjectModel, SynthEEGSpec, rng_for
from e2h.synth.plan import BADCHAN_STREAM, schedule, subject_index
from e2h.synth.render import render_run
from e2h.synth.settings import SynthEEGSettings
from e2h.synth.subject import build_subject_model

log = logging.getLogger(__name__)

FRESH_RUN = 100  # first run number of fresh trials (recorded runs count from 1)
UV_TO_V = 1e-6


def fresh_schedule(keywords: Sequence[str], n_per_keyword: int, rng: np.random.Generator
                   ) -> list[str]:
    """``n_per_keyword`` trials of each keyword, in a random order."""
    trials = [k for k in keywords for _ in range(int(n_per_keyword))]
    return [trials[i] for i in rng.permutation(len(trials))]


def render_fresh_run(model: SubjectModel, keywords: Sequence[str], session: int, run: int,
                     gain_db: float) -> tuple[np.ndarray, pd.DataFrame]:
    """(recorded EEG (n_channels, n_samples) in volts, cue events: onset s, keyword,
    trial_id) of one fresh run, the keyword pattern ``gain_db`` above the subject's SNR."""
    spec = model.spec
    order = fresh_schedule(keywords, 1, rng_for(spec.seed, model.index, session, run))
    events, duration = schedule(spec, model.index, session, run, order, first_trial=0)
    rendered = render_run(model, events, duration, session, run)
    rendered = dataclasses.replace(rendered, task=rendered.task * np.float32(
        10 ** (gain_db / 20)))
    data = rendered.recorded(model, rng_for(spec.seed, model.index, session, run,
                                            BADCHAN_STREAM))
    cues = events[events["trial_index"] >= 0]
    table = pd.DataFrame({"onset": cues["onset"].to_numpy(float),
                          "duration": 0.0, "keyword": cues["trial_type"].to_numpy(),
                          "session": f"fresh-{session}",
                          "trial_id": [f"fresh-r{run}-t{int(i)}" for i in cues["trial_index"]]})
    return data.astype(np.float64) * UV_TO_V, table


def clean_features(data_v: np.ndarray, ch_names: Sequence[str], sfreq: float,
                   events: pd.DataFrame, preprocessor, features: FeatureSettings,
                   keywords: Sequence[str]) -> FeatureSet:
    """The fresh run cleaned by the subject's fitted preprocessing (causal, from the run's first
    sample) and cut into the decoders' features."""
    preprocessor.reset()
    preprocessor.warm_start(data_v[:, 0])
    cleaned = preprocessor.process(data_v)
    info = mne.create_info(list(preprocessor.ch_names), float(sfreq), "eeg")
    raw = mne.io.RawArray(cleaned, info, verbose=False)
    return build_features(raw, events, features, keywords, source="fresh trials")


def fresh_predictions(synth: SynthEEGSettings, words: Sequence[str], subset6: Sequence[str],
                      seed: int, subject: str, eeg_dir: Path, features_npz: Path,
                      decoder_dirs: Mapping[str, Sequence[Path]], band: tuple[float, float],
                      features: FeatureSettings, decoder: DecoderSettings,
                      fresh: FreshTrialsSettings, adaptation: AdaptationSettings,
                      out: Mapping[str, Path]) -> dict[str, float]:
    """Fresh trials of every keyword at every adaptation level, decoded by each decoder of each
    vocabulary; one predictions table per vocabulary (``out``: vocabulary → path).

    Args:
        decoder_dirs: vocabulary → the closed-loop decoders' folders (``model.pt``), each named
            by its decoder.
        band: the preprocessing band-pass, Hz.
    Returns: per vocabulary and decoder, the fresh trials' top-1 at each level.
    """
    spec = SynthEEGSpec.from_settings(synth, words, seed)
    model = build_subject_model(spec, subject, subject_index(subject))
    preprocessor = subject_preprocessor(eeg_dir, subject, band, model.ch_names, spec.sfreq)
    per_level = {}
    for i, level in enumerate(adaptation_levels(adaptation)):
        runs = []
        for r in range(int(fresh.trials_per_keyword)):
            run = FRESH_RUN + 1000 * i + r
            data, events = render_fresh_run(model, words, int(fresh.session), run, level)
            runs.append(clean_features(data, model.ch_names, spec.sfreq, events, preprocessor,
                                       features, list(words)))
        per_level[level] = runs
    decoders = {vocab: {Path(d).name: TrialDecoder.load(
        features_npz, Path(d).name, vocab, decoder,
        torch.load(Path(d) / "model.pt", weights_only=True), subset6=subset6, seed=seed)
        for d in dirs} for vocab, dirs in decoder_dirs.items()}
    metrics = {}
    for vocab, by_name in decoders.items():
        rows = []
        for name, trial_decoder in by_name.items():
            for level, runs in per_level.items():
                for trials in runs:
                    rows.append(_decoded(trials, trial_decoder, name, level))
        table = pd.concat(rows, ignore_index=True)
        with atomic_path(out[vocab]) as tmp:
            table.to_csv(tmp, sep="\t", index=False, float_format="%.6g")
        for (name, level), part in table.groupby(["decoder", "level_db"]):
            keywords = by_name[name].keywords
            proba = part[[f"{PROBA_PREFIX}{k}" for k in keywords]].to_numpy()
            predicted = np.array(keywords)[proba.argmax(1)]
            metrics[f"vocab{vocab}.{name}.level{level:g}.top1"] = float(
                np.mean(predicted == part["true"].to_numpy()))
    log.info("fresh trials of sub-%s: %s", subject, {k: round(v, 3) for k, v in metrics.items()})
    return metrics


def _decoded(trials: FeatureSet, trial_decoder: TrialDecoder, name: str,
             level: float) -> pd.DataFrame:
    """The trials of the decoder's vocabulary, decoded: decoder, level_db, trial_id, true,
    p_<keyword>."""
    names = np.array([str(k) for k in trials.keywords])[trials.y]
    keep = np.isin(names, trial_decoder.keywords)
    mine = trials.subset(keep)
    proba = trial_decoder.predict_proba(mine)
    table = pd.DataFrame(proba, columns=[f"{PROBA_PREFIX}{k}" for k in trial_decoder.keywords])
    table.insert(0, "true", names[keep])
    table.insert(0, "trial_id", mine.trial_id.astype(str))
    table.insert(0, "level_db", float(level))
    table.insert(0, "decoder", name)
    return table
