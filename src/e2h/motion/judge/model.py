"""The judge model: a 1-D convolutional motion encoder + keyword classifier, and its sizes.

:meth:`MotionJudge.embed` gives an embedding (B, E) for FID, diversity and multimodality;
:meth:`Judge.judge` keyword probabilities (K,); the keyword prototypes (mean training embedding
per keyword, a buffer of the model) are the "text" side of R-precision. A :class:`Judge` may hold
several members (an ensemble), whose probabilities it averages.
"""

from __future__ import annotations

from dataclasses import KW_ONLY, asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from e2h.motion.judge.features import judge_features
from e2h.motion.models import load_torch
from e2h.motion.settings import JudgeSettings


@dataclass(frozen=True)
class JudgeSizes:
    """Architecture: ``n_features`` in, ``width`` channels × ``n_layers`` convolutions
    (``kernel`` frames wide), an ``embed_dim`` embedding, ``n_keywords`` out."""

    n_features: int
    n_keywords: int
    _: KW_ONLY
    width: int
    embed_dim: int
    n_layers: int
    kernel: int = 5
    dropout: float = 0.1

    @classmethod
    def from_settings(cls, settings: JudgeSettings, n_features: int, n_keywords: int
                      ) -> JudgeSizes:
        return cls(n_features, n_keywords, width=int(settings.width),
                   embed_dim=int(settings.embed_dim), n_layers=int(settings.n_layers))


@dataclass(frozen=True, kw_only=True)
class JudgeTraining:
    """Optimisation and augmentation; ``steps``, ``batch_size``, ``lr``, ``augment_copies``,
    ``mirror`` and ``group_dropout`` come from ``motion.judge`` (:meth:`from_settings`), the
    rest are fixed."""

    steps: int
    batch_size: int
    lr: float
    weight_decay: float = 1e-3
    min_crop: int = 32        # feature frames per training crop (drawn per batch)
    max_crop: int = 96
    speed_range: tuple[float, float] = (0.75, 1.33)
    noise: float = 0.02       # Gaussian noise on the normalised features
    augment_copies: int       # augmented copies per training clip (see augment_points)
    travel_scale: tuple[float, float] = (0.7, 4.0)
    yaw_rate_max: float = 0.8            # rad/s
    shoulder_width_scale: tuple[float, float] = (0.9, 1.6)
    torso_height_scale: tuple[float, float] = (0.85, 1.15)
    arm_rotation_deg: float = 30.0
    mirror: bool = False      # also train on the left-right mirror image of every clip
    group_dropout: float = 0.0  # chance that a feature group of a crop is set to its mean

    @classmethod
    def from_settings(cls, settings: JudgeSettings, **fixed: object) -> JudgeTraining:
        """The configured values, plus any of the fixed ones given by keyword."""
        return cls(steps=int(settings.steps), batch_size=int(settings.batch_size),
                   lr=float(settings.lr), augment_copies=int(settings.augment_copies),
                   mirror=bool(settings.mirror),
                   group_dropout=float(settings.group_dropout), **fixed)


class MotionJudge(nn.Module):
    """Features (B, T, F) (normalised) → embedding (B, E) → keyword logits (B, K).

    1-D convolutions (ReLU, stride 1, ``kernel`` wide) then mean + max pooling over time, so
    clips of any length ≥ 1 frame are accepted.
    """

    def __init__(self, sizes: JudgeSizes):
        super().__init__()
        self.sizes = sizes
        layers: list[nn.Module] = []
        width_in = sizes.n_features
        for _ in range(sizes.n_layers):
            layers += [nn.Conv1d(width_in, sizes.width, sizes.kernel, padding=sizes.kernel // 2),
                       nn.ReLU(), nn.Dropout(sizes.dropout)]
            width_in = sizes.width
        self.conv = nn.Sequential(*layers)
        self.project = nn.Linear(2 * sizes.width, sizes.embed_dim)
        self.classify = nn.Linear(sizes.embed_dim, sizes.n_keywords)
        self.register_buffer("mean", torch.zeros(sizes.n_features))
        self.register_buffer("std", torch.ones(sizes.n_features))
        self.register_buffer("prototypes", torch.zeros(sizes.n_keywords, sizes.embed_dim))

    def embed(self, x: torch.Tensor) -> torch.Tensor:
        h = self.conv(x.transpose(1, 2))
        return self.project(torch.cat([h.mean(dim=2), h.amax(dim=2)], dim=1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.classify(F.relu(self.embed(x)))


@dataclass
class Judge:
    """A trained judge: one or more member networks (``motion.judge.ensemble``, trained with
    different seeds) with its joint set and keyword list.

    Its keyword probabilities are the mean of the members'; its embedding is the members'
    embeddings side by side (N·E), and so are its prototypes, so that distances in it are the
    sums of the members' squared distances. One member is the single judge exactly.
    """

    members: tuple[MotionJudge, ...]
    names: tuple[str, ...]
    keywords: tuple[str, ...]

    @property
    def prototypes(self) -> np.ndarray:
        """(K, N·E) keyword prototypes, float64."""
        return np.concatenate([m.prototypes.numpy() for m in self.members],
                              axis=1).astype(np.float64)

    @torch.no_grad()
    def judge(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(embedding (N·E,), keyword probabilities (K,)) of keypoints (T, J, 3) m."""
        feats = judge_features(points, self.names)
        embeddings, probs = [], []
        for model in self.members:
            model.eval()
            norm = (feats - model.mean.numpy()) / model.std.numpy()
            x = torch.from_numpy(norm.astype(np.float32))[None]
            emb = model.embed(x)
            embeddings.append(emb[0].numpy().astype(np.float64))
            probs.append(F.softmax(model.classify(F.relu(emb)), dim=-1)[0].numpy()
                         .astype(np.float64))
        return np.concatenate(embeddings), np.mean(probs, axis=0)

    def state(self, training: JudgeTraining) -> dict:
        state = {"sizes": asdict(self.members[0].sizes), "training": asdict(training),
                 "names": list(self.names), "keywords": list(self.keywords)}
        if len(self.members) == 1:
            return state | {"state_dict": self.members[0].state_dict()}
        return state | {"member_state_dicts": [m.state_dict() for m in self.members]}

    @classmethod
    def load(cls, path: Path | str) -> Judge:
        """The judge of a model file (``judge.pt``)."""
        return cls.from_state(load_torch(path))

    @classmethod
    def from_state(cls, state: dict) -> Judge:
        dicts = state.get("member_state_dicts") or [state["state_dict"]]
        members = []
        for state_dict in dicts:
            model = MotionJudge(JudgeSizes(**state["sizes"]))
            model.load_state_dict(state_dict)
            model.eval()
            members.append(model)
        return cls(tuple(members), tuple(state["names"]), tuple(state["keywords"]))
