"""Model files and training plumbing shared by the tokenizer, the LM and the judge.

A model file (``results/motion/model/{tokenizer,lm,judge}.pt``) is a dict of plain values and
tensors, written atomically (:func:`save_torch`) and read with ``weights_only=True``
(:func:`load_torch`). :class:`TrainedModel` is what a training run hands its command to log.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from e2h.errors import E2HInputError
from e2h.io_utils import atomic_path

log = logging.getLogger(__name__)

Progress = Callable[[int, Mapping[str, float]], None]


def load_torch(path: Path | str) -> dict:
    """A model file (dict of plain values and tensors), read with ``weights_only=True``.

    Raises:
        E2HInputError: the file is missing or not a readable model file.
    """
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise E2HInputError(path, "<file>", "does not exist") from None
    except (RuntimeError, OSError, EOFError) as err:
        raise E2HInputError(path, "<file>", f"not a readable model file ({err})") from None


def save_torch(path: Path | str, state: dict) -> None:
    """Write a model file atomically."""
    with atomic_path(path) as tmp:
        torch.save(state, tmp)


def set_threads(n: int) -> None:
    """torch's intra-op threads (at least 1): the job's ``--threads``."""
    torch.set_num_threads(max(1, int(n)))


def progress_logger(name: str) -> Progress:
    """A training progress callback that logs every 100th step's values."""
    def report(step: int, values: Mapping[str, float]) -> None:
        if step % 100 == 0:
            log.info("%s step %d: %s", name, step, {k: round(v, 4) for k, v in values.items()})
    return report


@dataclass(frozen=True)
class TrainedModel:
    """A finished training run: its sizes and optimisation settings (dataclasses), the summary
    written beside the model file, the loss history (one entry per 10 steps) and its seconds."""

    sizes: Any
    training: Any
    summary: dict[str, Any]
    history: dict[str, list[float]]
    seconds: float

    def final_metrics(self) -> dict[str, float]:
        """``final_<name>``: the last history value of each curve (as logged to MLflow)."""
        return {f"final_{k}": v for k, v in self.summary["final"].items()}
