"""The text-to-motion metrics of the generation evaluation, on judge embeddings.

They follow the text-to-motion literature (Guo et al. 2022): R-precision with 32 candidates
(each motion ranks the keyword prototypes of a batch of 32 motion/keyword pairs by Euclidean
distance; candidates with the motion's own keyword count as its description), FID between
embedding Gaussians, diversity (mean distance of random pairs) and multimodality (mean distance
of random pairs with the same keyword).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import linalg


def r_precision(embeddings: np.ndarray, labels: np.ndarray, prototypes: np.ndarray,
                rng: np.random.Generator, batch_size: int = 32, top_k: Sequence[int] = (1, 2, 3),
                repeats: int = 20) -> dict[int, float]:
    """R-precision with ``batch_size`` candidates (the T2M protocol).

    The pairs are shuffled into batches of ``batch_size`` (fewer pairs than that: one batch of
    all); each motion ranks the batch's keyword prototypes by Euclidean distance; its own
    keyword is retrieved at rank r = 1 + the number of candidates with another keyword that
    are strictly closer. Averaged over ``repeats`` shuffles.
    """
    n = len(embeddings)
    hits = {k: [] for k in top_k}
    for _ in range(repeats):
        order = rng.permutation(n)
        size = min(batch_size, n)
        for start in range(0, n - size + 1, size):
            idx = order[start:start + size]
            cand = prototypes[labels[idx]]                         # (B, E)
            dist = np.linalg.norm(embeddings[idx][:, None] - cand[None], axis=-1)  # (B, B)
            own = dist[np.arange(size), np.arange(size)]
            other = labels[idx][None, :] != labels[idx][:, None]
            rank = 1 + ((dist < own[:, None]) & other).sum(1)
            for k in top_k:
                hits[k].append((rank <= k).astype(float))
    return {k: float(np.concatenate(v).mean()) for k, v in hits.items()}


def keyword_matched_weights(labels: np.ndarray, reference_labels: np.ndarray) -> np.ndarray:
    """Weights (N,) of the clips with keyword ``labels`` (N,) that give every keyword the share
    it has in ``reference_labels`` (M,), split evenly over its clips; a keyword the reference
    lacks weighs 0. They sum to 1 (all zero when no keyword is shared)."""
    labels, reference_labels = np.asarray(labels), np.asarray(reference_labels)
    keys, counts = np.unique(labels, return_counts=True)
    per_clip = dict(zip(keys.tolist(), counts.tolist(), strict=True))
    share = {k: float(np.mean(reference_labels == k)) for k in per_clip}
    weights = np.array([share[k] / per_clip[k] for k in labels.tolist()])
    total = weights.sum()
    return weights / total if total > 0 else weights


def fid(a: np.ndarray, b: np.ndarray, eps: float = 1e-6,
        weights_b: np.ndarray | None = None) -> float:
    """Fréchet distance between Gaussians fitted to embeddings a (N, E) and b (M, E), b's clips
    weighted by ``weights_b`` (M,) if given (:func:`keyword_matched_weights`: the text-to-motion
    protocol generates one motion per test description, so both sets have the same keyword mix;
    without the weights a set with another mix is far by its mix alone)."""
    mu_a = a.mean(0)
    mu_b = np.average(b, axis=0, weights=weights_b)   # the mean when no weights
    cov_a = np.cov(a, rowvar=False) + eps * np.eye(a.shape[1])
    cov_b = np.cov(b, rowvar=False, aweights=weights_b) + eps * np.eye(b.shape[1])
    covmean = linalg.sqrtm(cov_a @ cov_b)
    if np.iscomplexobj(covmean):
        covmean = covmean.real
    return float(np.sum((mu_a - mu_b) ** 2) + np.trace(cov_a + cov_b - 2 * covmean))


def diversity(embeddings: np.ndarray, rng: np.random.Generator, n_pairs: int = 300) -> float:
    """Mean distance between random pairs of embeddings (N, E)."""
    n = len(embeddings)
    a, b = rng.integers(0, n, n_pairs), rng.integers(0, n, n_pairs)
    keep = a != b
    return float(np.linalg.norm(embeddings[a[keep]] - embeddings[b[keep]], axis=-1).mean())


def multimodality(embeddings: np.ndarray, labels: np.ndarray, rng: np.random.Generator,
                  n_pairs: int = 10) -> float:
    """Mean distance between random pairs of embeddings with the same keyword (per keyword,
    ``n_pairs`` pairs; keywords with fewer than 2 clips are skipped)."""
    out = []
    for k in np.unique(labels):
        idx = np.flatnonzero(labels == k)
        if len(idx) < 2:
            continue
        a, b = rng.choice(idx, n_pairs), rng.choice(idx, n_pairs)
        keep = a != b
        out.extend(np.linalg.norm(embeddings[a[keep]] - embeddings[b[keep]], axis=-1))
    return float(np.mean(out)) if out else float("nan")


def top1_accuracy(probs: np.ndarray, labels: np.ndarray) -> float:
    return float((probs.argmax(1) == labels).mean())


STILL_SPEED_MPS = 0.15   # a frame is still when no joint moves faster than this


def still_frames(points: np.ndarray, fps: float) -> np.ndarray:
    """(T - 1,) bool: the frame steps of keypoints (T, J, 3) m in which no joint moves faster
    than :data:`STILL_SPEED_MPS`."""
    return np.linalg.norm(np.diff(points, axis=0), axis=2).max(axis=1) * fps < STILL_SPEED_MPS


def is_frozen(points: np.ndarray, fps: float) -> bool:
    """Whether keypoints (T, J, 3) m hold one pose: still (:func:`still_frames`) in more than
    half their frame steps. A judge may still name such a clip as its keyword (a held dance
    pose judged dancing)."""
    return bool(still_frames(points, fps).mean() > 0.5)


def frozen_share(clips: Sequence[np.ndarray], fps: float) -> float:
    """The share of clips (each (T, J, 3) m) that are frozen (:func:`is_frozen`); NaN for
    none. The generation table reports it beside judge top-1."""
    if not clips:
        return float("nan")
    return float(np.mean([is_frozen(c, fps) for c in clips]))
