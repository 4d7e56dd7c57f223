"""The closed-loop episodes of one subject × vocabulary × strategy (``e2h closedloop episodes``):
for every decoder and controller, ``episodes_per_intent`` episodes of every intent
(:mod:`e2h.closedloop.episode`), their summary and success curve, in one JSON result.

Each episode has its own seed, the same for every strategy (common random numbers: strategies
meet the same trials and executions as long as they make the same choices). An attempt's fixed
time is ``closedloop.protocol``, falling back to the synthetic protocol's fixation, cue and
silent-speech window; decoding and generation take the configured seconds (the same in every
run, so one config gives one table) or, with ``measured``, this machine's wall time. The
measured times are in the result JSON either way.
"""

from __future__ import annotations

import json
import logging
import zlib
from collections.abc import Callable, Mapping, Sequence
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np

from e2h.closedloop.calibration import (
    decoder_temperature,
    robot_ceiling,
    robot_reject_likelihoods,
)
from e2h.closedloop.episode import AttemptTiming, EpisodeResult, run_episode
from e2h.closedloop.executions import ExecutionTable
from e2h.closedloop.metrics import budget_grid, success_curve, summarize
from e2h.closedloop.settings import MEASURED, ClosedLoopSettings, ProtocolSettings
from e2h.closedloop.strategies import FeedbackAwareStrategy, Strategy, make_strategy
from e2h.closedloop.trials import TrialPool
from e2h.errors import E2HInputError
from e2h.io_utils import write_json
from e2h.synth.settings import ProtocolSettings as SynthProtocolSettings

log = logging.getLogger(__name__)

# (decoder name, its folder) → seconds to decode one trial
DecodeSeconds = Callable[[str, Path], float]


def attempt_timing(protocol: ProtocolSettings, synthetic: SynthProtocolSettings,
                   measured_decode_s: float) -> AttemptTiming:
    """The attempt's fixed parts: ``closedloop.protocol`` keys, falling back to the synthetic
    protocol's ``fixation_s``, ``cue_s`` and ``speech_s`` (the thinking window), in s; the
    decoding (``protocol.decode_s``, or ``measured_decode_s`` when it is ``measured``), the
    subject's decision and rest and the reset after a fall."""
    decode_s = measured_decode_s if protocol.decode_s == MEASURED else protocol.decode_s
    fallback = {"fixation_s": synthetic.fixation_s, "cue_s": synthetic.cue_s,
                "thinking_s": synthetic.speech_s}
    values = {k: float(getattr(protocol, k) if getattr(protocol, k) is not None else v)
              for k, v in fallback.items()}
    return AttemptTiming(decode_s=float(decode_s), decide_s=float(protocol.decide_s),
                         rest_s=float(protocol.rest_s),
                         fall_reset_s=float(protocol.fall_reset_s), **values)


def episode_seed(seed: int, subject: str, vocab: str, decoder: str, index: int) -> int:
    """Per-episode seed, the same for every strategy (common random numbers: strategies meet
    the same trials and executions as long as they make the same choices)."""
    return int(zlib.crc32(f"{seed}/{subject}/{vocab}/{decoder}/{index}".encode()))


def run_decoder_episodes(pool: TrialPool, decoder: str, subject: str, vocab: str,
                         strategy: Strategy, executions: ExecutionTable, timing: AttemptTiming,
                         settings: ClosedLoopSettings, motion_of: Mapping[str, str], seed: int,
                         adaptation_db: float = 0.0) -> list[EpisodeResult]:
    """``episodes_per_intent`` episodes of every intent of ``pool`` (round-robin over intents);
    ``motion_of``: vocabulary word → the motion the robot performs, ``seed``: the root seed,
    ``adaptation_db``: the subject's SNR step per failed attempt (capped at
    ``closedloop.adaptation.cap_db``)."""
    episodes = []
    index = 0
    for _ in range(int(settings.episodes_per_intent)):
        for intent in pool.intents():
            rng = np.random.default_rng(episode_seed(int(seed), subject, vocab, decoder, index))
            index += 1
            episodes.append(run_episode(intent, pool.keywords, motion_of,
                                        pool.sampler(intent, rng), strategy, executions,
                                        timing, float(settings.budget_s), rng,
                                        float(adaptation_db),
                                        float(settings.adaptation.cap_db)))
    return episodes


def strategy_description(strategy: Strategy, keywords: Sequence[str]) -> dict[str, Any]:
    """What the strategy knew, for the result JSON: its name, and for feedback-aware the
    temperature and the per-keyword rejection likelihoods."""
    if not isinstance(strategy, FeedbackAwareStrategy):
        return {"name": strategy.name}
    weights = np.broadcast_to(np.asarray(strategy.reject_weight, float), (len(keywords),))
    return {"name": strategy.name, "temperature": float(strategy.temperature),
            "memory": strategy.memory,
            "reject_weight": {k: round(float(w), 4) for k, w in zip(keywords, weights,
                                                                    strict=True)}}


def read_latency(path: Path) -> dict[str, float]:
    """Generation seconds per motion keyword, measured (``e2h closedloop execute --latency``)."""
    try:
        return json.loads(path.read_text())["generation_s"]
    except (OSError, json.JSONDecodeError, KeyError) as err:
        raise E2HInputError(path, "generation_s", f"unreadable ({err})") from None


def generation_seconds(protocol: ProtocolSettings, measured: Mapping[str, float]
                       ) -> dict[str, float]:
    """Seconds an attempt spends generating each keyword's clip: ``protocol.generation_s``
    for every keyword of ``measured``, or ``measured`` itself when it is ``measured``."""
    if protocol.generation_s == MEASURED:
        return dict(measured)
    return {keyword: float(protocol.generation_s) for keyword in measured}


def closed_loop_episodes(settings: ClosedLoopSettings, subject: str, vocab: str,
                         strategy_name: str, decoder_dirs: Sequence[Path],
                         executions_path: Path, latency_path: Path,
                         decode_seconds: DecodeSeconds, synthetic_protocol: SynthProtocolSettings,
                         motion_of: Mapping[str, str], seed: int, out: Path,
                         fresh_trials: Path | None = None) -> dict[str, float]:
    """Every decoder × adaptation step × controller's episodes; the result JSON ``out``
    (summary, timing, success curve over :func:`~e2h.closedloop.metrics.budget_grid`, every
    episode).

    Args:
        decoder_dirs: decoder folders (``predictions.tsv``), named by the decoder.
        fresh_trials: the subject's fresh trials of this vocabulary (``e2h closedloop fresh``);
            None: the decoders' held-out trials, and no adaptation (step 0 only).
        decode_seconds: the decoder's measured time per trial (used with
            ``protocol.decode_s: measured``, recorded in the JSON either way).
        synthetic_protocol: ``synth.eeg.protocol`` (``fixation_s``, ``cue_s``, ``speech_s``).
        motion_of: vocabulary word → motion keyword; ``seed``: the config's root seed.

    Returns: the metrics ``{decoder}.{controller}.{summary key}``.
    """
    measured_generation = read_latency(latency_path)
    latency = generation_seconds(settings.protocol, measured_generation)
    tables = {c: ExecutionTable.read(executions_path, latency, c) for c in settings.controllers}
    budgets = budget_grid(float(settings.budget_s))
    payload: dict[str, Any] = {"subject": subject, "vocab": vocab, "strategy": strategy_name,
                               "budget_s": float(settings.budget_s),
                               "budgets_s": budgets.tolist(), "runs": []}
    metrics: dict[str, float] = {}
    steps = tuple(settings.adaptation.steps_db) if fresh_trials is not None else (0.0,)
    for folder in decoder_dirs:
        decoder = folder.name
        pool = (TrialPool.from_predictions(fresh_trials, decoder) if fresh_trials is not None
                else TrialPool.from_predictions(folder / "predictions.tsv"))
        measured_decode_s = float(decode_seconds(decoder, folder))
        timing = attempt_timing(settings.protocol, synthetic_protocol, measured_decode_s)
        measured = {"decode_s": measured_decode_s, "generation_s": measured_generation,
                    "used": {"decode_s": settings.protocol.decode_s,
                             "generation_s": settings.protocol.generation_s}}
        metrics[f"{decoder}.measured_decode_s"] = measured_decode_s
        temperature = decoder_temperature(folder / "predictions.tsv")
        # what the strategy knows depends on the decoder and the robot, not the adaptation step
        strategies = {c: make_strategy(strategy_name, settings.feedback_aware,
                                       measured_reject=robot_reject_likelihoods(
                                           t, pool.keywords, motion_of),
                                       temperature=temperature)
                      for c, t in tables.items()}
        ceilings = {c: robot_ceiling(t, pool.intents(), motion_of) for c, t in tables.items()}
        for step, (controller, executions) in product(steps, tables.items()):
            strategy = strategies[controller]
            episodes = run_decoder_episodes(pool, decoder, subject, vocab, strategy, executions,
                                            timing, settings, motion_of, seed, step)
            summary = summarize(episodes) | {"robot_ceiling": ceilings[controller]}
            payload["runs"].append({
                "decoder": decoder, "controller": controller,
                "executed_by": executions.executed_by, "adaptation_db": float(step),
                "trials": "recorded" if fresh_trials is None else "fresh",
                "strategy": strategy_description(strategy, pool.keywords),
                "summary": summary,
                "timing": timing.__dict__ | {"protocol_s": timing.protocol_s},
                "measured_latency": measured,
                "success_curve": success_curve(episodes, budgets).tolist(),
                "episodes": [e.to_dict() for e in episodes]})
            prefix = f"{decoder}.{controller}" + (f".adapt{step:g}" if step else "")
            metrics |= {f"{prefix}.{k}": v for k, v in summary.items()}
            log.info("sub-%s vocab-%s %s %s %s adaptation %g dB: success %.3f, attempts %.2f, "
                     "attempt top-1 %.3f", subject, vocab, strategy_name, decoder, controller,
                     step, summary["success_rate"], summary["mean_attempts"],
                     summary["attempt_top1"])
    write_json(out, payload)
    return metrics
