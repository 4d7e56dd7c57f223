"""The motion judge: a motion encoder + keyword classifier, and the text-to-motion metrics.

The judge sees only the joints a robot also has: the SMPL joints named by the robot spec's
keypoints (the mapping the retargeting uses: pelvis, knees, ankles, toes, shoulders, elbows,
wrists for the Tien Kung), so one model judges human clips (npz, BVH, joints .npy) and robot
clips (MuJoCo forward kinematics of ``qpos`` at the keypoint sites). Its input features
(:func:`judge_features`) are scale-free: positions and velocities are divided by the body's leg
length (pelvis → knee → ankle), heights are above the clip's floor, everything is in the body's
heading frame (from the shoulder line), and the pose is read as limb *directions*, which the
retargeting preserves (it changes segment lengths, not directions).

It is trained on library clips only (never on generated ones), with random crops and speed
changes, and, with ``augment_copies`` > 0, on changed copies of them (:func:`augment_points`:
travel speed, path curvature, torso shape), and provides:

* :meth:`MotionJudge.embed`: an embedding (B, E) for FID, diversity and multimodality;
* keyword probabilities (B, n_keywords);
* keyword prototypes (mean training embedding per keyword), the "text" side of R-precision.

Metrics follow the text-to-motion literature (Guo et al. 2022): R-precision with 32 candidates
(each motion ranks the keyword prototypes of a batch of 32 motion/keyword pairs by Euclidean
distance; candidates with the motion's own keyword count as its description), FID between
embedding Gaussians, diversity (mean distance of random pairs) and multimodality (mean distance
of random pairs with the same keyword).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from scipy import linalg
from torch import nn
from torch.nn import functional as F

from e2h.errors import E2HInputError
from e2h.formats.skeleton import JOINT_INDEX, SMPL_JOINTS
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel

FPS = 30.0
MIN_FRAMES = 8


# --- representation ---------------------------------------------------------------------------

def judge_joint_names(keypoints: Sequence[str]) -> tuple[str, ...]:
    """The judge's joints: the robot keypoints, in SMPL order (must include pelvis, knees,
    ankles and shoulders)."""
    names = tuple(n for n in SMPL_JOINTS if n in set(keypoints))
    needed = {"pelvis", "left_knee", "right_knee", "left_ankle", "right_ankle",
              "left_shoulder", "right_shoulder"}
    if not needed <= set(names):
        raise ValueError(f"judge needs keypoints {sorted(needed - set(names))}")
    return names


# Limb edges the judge reads as directions (only those whose joints the robot has are used).
# Retargeting keeps the human's limb *directions* with the robot's segment lengths, so
# direction features are the same for a clip and its robot version, whatever the proportions.
JUDGE_EDGES: tuple[tuple[str, str], ...] = (
    ("pelvis", "left_knee"), ("left_knee", "left_ankle"), ("left_ankle", "left_foot"),
    ("pelvis", "right_knee"), ("right_knee", "right_ankle"), ("right_ankle", "right_foot"),
    ("pelvis", "left_shoulder"), ("pelvis", "right_shoulder"),
    ("left_shoulder", "left_elbow"), ("left_elbow", "left_wrist"),
    ("right_shoulder", "right_elbow"), ("right_elbow", "right_wrist"),
)


def judge_features(points: np.ndarray, names: Sequence[str], fps: float = FPS) -> np.ndarray:
    """Proportion-free features (T - 1, 6·E + 4 + n_feet) of keypoints (T, J, 3) m z-up.

    Per frame, in the heading frame (from the shoulder line): unit directions of the limb edges
    of :data:`JUDGE_EDGES` present in ``names`` (E·3) and their rates of change (E·3, per s),
    pelvis height, yaw rate (rad/s), pelvis planar velocity (2), and the heights of the ankle
    and foot keypoints above the clip's floor; lengths in leg lengths (pelvis → knee → ankle).
    """
    idx = {n: i for i, n in enumerate(names)}
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[1:] != (len(names), 3) or p.shape[0] < 2:
        raise ValueError(f"keypoints must be (T >= 2, {len(names)}, 3), got {p.shape}")
    leg = np.median(np.concatenate([
        np.linalg.norm(p[:, idx[f"{s}_knee"]] - p[:, idx["pelvis"]], axis=-1)
        + np.linalg.norm(p[:, idx[f"{s}_ankle"]] - p[:, idx[f"{s}_knee"]], axis=-1)
        for s in ("left", "right")]))
    p = p / max(leg, 1e-6)
    feet = [idx[n] for n in names if n.endswith(("_ankle", "_foot"))]
    p[..., 2] -= np.percentile(p[:, feet, 2].min(axis=1), 2)
    left = p[:, idx["left_shoulder"]] - p[:, idx["right_shoulder"]]
    theta = np.arctan2(-left[:, 0], left[:, 1])
    c, s = np.cos(-theta), np.sin(-theta)
    rot = np.zeros((len(p), 3, 3))
    rot[:, 0, 0], rot[:, 0, 1], rot[:, 1, 0], rot[:, 1, 1], rot[:, 2, 2] = c, -s, s, c, 1.0
    edges = [(idx[a], idx[b]) for a, b in JUDGE_EDGES if a in idx and b in idx]
    vec = np.stack([p[:, b] - p[:, a] for a, b in edges], axis=1)
    vec = np.einsum("tij,tkj->tki", rot, vec)
    unit = vec / np.maximum(np.linalg.norm(vec, axis=-1, keepdims=True), 1e-9)
    n = len(p) - 1
    root = p[:, idx["pelvis"]]
    rate = np.diff(unit, axis=0).reshape(n, -1) * fps
    yaw = np.angle(np.exp(1j * np.diff(theta)))[:, None] * fps
    root_vel = np.einsum("tij,tj->ti", rot[:-1], np.diff(root, axis=0))[:, :2] * fps
    return np.concatenate([unit[:-1].reshape(n, -1), rate, root[:-1, 2:3], yaw, root_vel,
                           p[:-1, feet, 2]], axis=1)


# --- readers ----------------------------------------------------------------------------------

@dataclass
class JudgedClip:
    """Keypoints of one clip for the judge: ``points`` (T, J, 3) m at 30 fps."""

    path: Path
    points: np.ndarray
    keyword: str


def _bvh_keyword(path: Path) -> str:
    index = path.parent / "INDEX.tsv"
    if index.is_file():
        import csv

        with open(index, newline="") as handle:
            for row in csv.DictReader(handle, delimiter="\t"):
                if row.get("file") == path.name:
                    return row.get("keyword", "")
    return ""


def load_human_points(path: Path | str, names: Sequence[str],
                      motion_config: Mapping | None = None) -> JudgedClip:
    """Keypoints of a human clip: common-format npz, AMASS npz, BVH or joints ``.npy``.

    ``.npy`` (the plug-in format for clips of an external text-to-motion model): joints
    (T, 24, 3) in metres, z up, SMPL order, 30 fps.
    """
    from e2h.formats.motion_clip import load_clip
    from e2h.motion.io import read_amass, read_bvh

    path = Path(path)
    motion = dict(motion_config or {})
    keyword = ""
    if path.suffix.lower() == ".bvh":
        keyword = _bvh_keyword(path)
        clip = read_bvh(path, keyword=keyword, joint_map=motion.get("bvh_joint_map"),
                        stature_m=float(motion.get("bvh_stature_m", 1.55)),
                        up_axis=motion.get("bvh_up_axis", "y"))
        joints = clip.joints
    elif path.suffix.lower() == ".npy":
        try:
            joints = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as err:
            raise E2HInputError(path, "<file>", f"not a readable .npy ({err})") from None
        if joints.ndim != 3 or joints.shape[1:] != (len(SMPL_JOINTS), 3):
            raise E2HInputError(path, "joints", f"expected (T, 24, 3), got {joints.shape}")
        if not np.isfinite(joints).all():
            frame = int(np.argwhere(~np.isfinite(joints))[0][0])
            raise E2HInputError(path, f"joints frame {frame}", "non-finite value")
    else:
        from e2h.formats.motion_clip import load_npz

        files = set(load_npz(path))
        if "joints" in files:
            clip = load_clip(path)
        elif "poses" in files:
            clip = read_amass(path, keyword="", smpl_model_dir=motion.get("smpl_model_dir"))
        else:
            raise E2HInputError(path, "joints", "neither a motion clip (joints) nor AMASS "
                                "(poses); robot clips need --robot")
        joints, keyword = clip.joints, clip.keyword
    if len(joints) < MIN_FRAMES:
        raise E2HInputError(path, "joints", f"{len(joints)} frames; the judge needs "
                            f"{MIN_FRAMES}")
    return JudgedClip(path, np.asarray(joints)[:, [JOINT_INDEX[n] for n in names]], keyword)


def robot_points(qpos: np.ndarray, robot: RobotModel, names: Sequence[str]) -> np.ndarray:
    """Robot keypoint positions (T, J, 3) m for ``qpos`` (T, nq), in the judge's joint order."""
    index = {n: k for k, n in enumerate(robot.keypoint_names)}
    missing = [n for n in names if n not in index]
    if missing:
        raise ValueError(f"robot has no keypoints {missing}")
    out = np.zeros((len(qpos), len(names), 3))
    sites = robot.keypoint_sites[[index[n] for n in names]]
    for t, q in enumerate(qpos):
        robot.forward(q)
        out[t] = robot.data.site_xpos[sites]
    return out


def load_robot_points(path: Path | str, names: Sequence[str], robot: RobotModel) -> JudgedClip:
    """Keypoints of a robot clip npz (``qpos``, ``fps``, ``keyword``) via forward kinematics."""
    clip = RobotClip.load(path, robot)
    qpos, fps = clip.qpos, clip.fps
    points = robot_points(qpos, robot, names)
    if abs(fps - FPS) > 1e-6:
        t_in = np.arange(len(points)) / fps
        t_out = np.arange(int(np.floor(t_in[-1] * FPS)) + 1) / FPS
        flat = points.reshape(len(points), -1)
        points = np.stack([np.interp(t_out, t_in, flat[:, k]) for k in range(flat.shape[1])],
                          1).reshape(len(t_out), len(names), 3)
    if len(points) < MIN_FRAMES:
        raise E2HInputError(path, "qpos", f"{len(points)} frames; the judge needs {MIN_FRAMES}")
    return JudgedClip(path, points, clip.keyword)


# --- the model --------------------------------------------------------------------------------

@dataclass(frozen=True)
class JudgeSizes:
    n_features: int
    n_keywords: int
    width: int = 128
    embed_dim: int = 64
    n_layers: int = 3
    kernel: int = 5
    dropout: float = 0.1


@dataclass(frozen=True)
class JudgeTraining:
    steps: int = 1000
    batch_size: int = 32
    lr: float = 2e-3
    weight_decay: float = 1e-3
    min_crop: int = 32        # feature frames per training crop (drawn per batch)
    max_crop: int = 96
    speed_range: tuple[float, float] = (0.75, 1.33)
    noise: float = 0.02       # Gaussian noise on the normalised features
    augment_copies: int = 0   # augmented copies per training clip (see augment_points)
    travel_scale: tuple[float, float] = (0.7, 4.0)
    yaw_rate_max: float = 0.8            # rad/s
    shoulder_width_scale: tuple[float, float] = (0.9, 1.6)
    torso_height_scale: tuple[float, float] = (0.85, 1.15)
    arm_rotation_deg: float = 30.0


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
    """A trained judge with its joint set and keyword list."""

    model: MotionJudge
    names: tuple[str, ...]
    keywords: tuple[str, ...]

    def _tensor(self, points: np.ndarray) -> torch.Tensor:
        feats = judge_features(points, self.names)
        norm = (feats - self.model.mean.numpy()) / self.model.std.numpy()
        return torch.from_numpy(norm.astype(np.float32))[None]

    @torch.no_grad()
    def judge(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(embedding (E,), keyword probabilities (K,)) of keypoints (T, J, 3) m."""
        self.model.eval()
        x = self._tensor(points)
        emb = self.model.embed(x)
        probs = F.softmax(self.model.classify(F.relu(emb)), dim=-1)
        return emb[0].numpy().astype(np.float64), probs[0].numpy().astype(np.float64)

    def state(self, training: JudgeTraining) -> dict:
        return {"sizes": asdict(self.model.sizes), "training": asdict(training),
                "names": list(self.names), "keywords": list(self.keywords),
                "state_dict": self.model.state_dict()}

    @classmethod
    def from_state(cls, state: dict) -> Judge:
        model = MotionJudge(JudgeSizes(**state["sizes"]))
        model.load_state_dict(state["state_dict"])
        model.eval()
        return cls(model, tuple(state["names"]), tuple(state["keywords"]))


def augment_points(points: np.ndarray, names: Sequence[str], rng: np.random.Generator,
                   training: JudgeTraining) -> np.ndarray:
    """A randomly changed copy of keypoints (T, J, 3) m z-up, for training the judge on
    motion it will meet elsewhere (real mocap, other bodies), not only on the synthetic
    library's exact forms:

    * travel: the pelvis's planar displacement from frame 0 scaled by a log-uniform factor in
      ``travel_scale`` (the same steps covering more or less ground: real walking and running
      travel several times faster than the synthetic gaits);
    * path curvature: the body turned about the vertical at a constant rate, uniform in
      ±``yaw_rate_max`` rad/s, its travel turning with it (walking along a curve is still
      walking);
    * torso shape: the shoulders' offsets from their midpoint (and the arms with them) scaled
      by a factor in ``shoulder_width_scale``, the midpoint's height above the pelvis by one in
      ``torso_height_scale`` (mocap skeletons place shoulder joints differently from SMPL).

    * arm posture: each arm (elbow, wrist) turned about its shoulder by a fixed rotation of up
      to ``arm_rotation_deg`` about a random axis (a wave or a guard held higher or lower).

    Leg segment directions, and so everything the judge reads from the legs, are unchanged.
    """
    from scipy.spatial.transform import Rotation

    idx = {n: i for i, n in enumerate(names)}
    p = np.array(points, dtype=np.float64)
    n = len(p)
    # torso shape
    ls, rs = idx["left_shoulder"], idx["right_shoulder"]
    arms = {"left": [ls] + [idx[j] for j in ("left_elbow", "left_wrist") if j in idx],
            "right": [rs] + [idx[j] for j in ("right_elbow", "right_wrist") if j in idx]}
    mid = 0.5 * (p[:, ls] + p[:, rs])
    width = float(rng.uniform(*training.shoulder_width_scale))
    height = float(rng.uniform(*training.torso_height_scale))
    pelvis = p[:, idx["pelvis"]]
    new_mid = pelvis + (mid - pelvis) * np.array([1.0, 1.0, height])
    for chain in arms.values():
        shoulder = p[:, chain[0]]
        moved = new_mid + width * (shoulder - mid)
        p[:, chain] += (moved - shoulder)[:, None]
        axis = rng.normal(size=3)
        angle = np.radians(float(rng.uniform(0.0, training.arm_rotation_deg)))
        turn = Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle).as_matrix()
        rest = p[:, chain[1:]] - p[:, chain[:1]]
        p[:, chain[1:]] = p[:, chain[:1]] + rest @ turn.T
    # travel and curvature
    root = p[:, idx["pelvis"], :2].copy()
    scale = float(np.exp(rng.uniform(*np.log(training.travel_scale))))
    steps = np.diff(root, axis=0) * scale
    yaw = float(rng.uniform(-1, 1)) * training.yaw_rate_max * np.arange(n) / FPS
    c, s = np.cos(yaw), np.sin(yaw)
    steps = np.stack([c[:-1] * steps[:, 0] - s[:-1] * steps[:, 1],
                      s[:-1] * steps[:, 0] + c[:-1] * steps[:, 1]], axis=1)
    new_root = root[0] + np.concatenate([np.zeros((1, 2)), np.cumsum(steps, axis=0)])
    rel = p[..., :2] - root[:, None]
    p[..., 0] = new_root[:, None, 0] + c[:, None] * rel[..., 0] - s[:, None] * rel[..., 1]
    p[..., 1] = new_root[:, None, 1] + s[:, None] * rel[..., 0] + c[:, None] * rel[..., 1]
    return p


def _speed_change(feats: np.ndarray, factor: float) -> np.ndarray:
    """Resample a feature sequence (T, F) in time by ``factor`` (>1 faster); velocity channels
    are not rescaled (the crop is re-timed, a cheap speed augmentation)."""
    n_out = max(2, int(round(len(feats) / factor)))
    t_in = np.arange(len(feats))
    t_out = np.linspace(0, len(feats) - 1, n_out)
    return np.stack([np.interp(t_out, t_in, feats[:, k]) for k in range(feats.shape[1])], 1)


def train_judge(clips: Sequence[tuple[np.ndarray, str]], names: Sequence[str],
                keywords: Sequence[str], sizes: JudgeSizes, training: JudgeTraining, seed: int,
                progress: Callable[[int, dict[str, float]], None] | None = None
                ) -> tuple[Judge, dict[str, list[float]]]:
    """Train on (keypoints (T, J, 3), keyword) library clips; returns the judge and its history.

    The keyword prototypes are the mean embeddings of the (uncropped) training clips.
    """
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    keyword_index = {k: i for i, k in enumerate(keywords)}
    n_clips = len(clips)
    if training.augment_copies > 0:
        clips = list(clips) + [(augment_points(p, names, rng, training), k)
                               for _ in range(training.augment_copies) for p, k in clips[:n_clips]]
    feats = [judge_features(p, names) for p, _ in clips]
    labels = np.array([keyword_index[k] for _, k in clips])
    stacked = np.concatenate(feats)
    mean, std = stacked.mean(0), np.maximum(stacked.std(0), 1e-3)
    norm = [((f - mean) / std).astype(np.float32) for f in feats]
    model = MotionJudge(sizes)
    model.mean.copy_(torch.from_numpy(mean.astype(np.float32)))
    model.std.copy_(torch.from_numpy(std.astype(np.float32)))
    optimiser = torch.optim.AdamW(model.parameters(), lr=training.lr,
                                  weight_decay=training.weight_decay)
    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimiser, lambda s: 0.5 * (1 + math.cos(math.pi * s / training.steps)))
    history: dict[str, list[float]] = {"loss": [], "accuracy": []}
    run_loss = run_acc = 0.0
    start = time.perf_counter()
    model.train()
    for step in range(training.steps):
        picks = rng.integers(0, len(norm), training.batch_size)
        seqs = [_speed_change(norm[k], float(rng.uniform(*training.speed_range)))
                for k in picks]
        crop = min(int(rng.integers(training.min_crop, training.max_crop + 1)),
                   min(len(q) for q in seqs))
        batch = np.empty((training.batch_size, crop, sizes.n_features), dtype=np.float32)
        for i, seq in enumerate(seqs):
            begin = int(rng.integers(0, len(seq) - crop + 1))
            batch[i] = seq[begin:begin + crop]
        x = torch.from_numpy(batch)
        x = x + training.noise * torch.randn_like(x)
        y = torch.from_numpy(labels[picks])
        logits = model(x)
        loss = F.cross_entropy(logits, y)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
        schedule.step()
        run_loss += float(loss.detach())
        run_acc += float((logits.argmax(1) == y).float().mean())
        if (step + 1) % 10 == 0:
            history["loss"].append(run_loss / 10)
            history["accuracy"].append(run_acc / 10)
            run_loss = run_acc = 0.0
            if progress:
                progress(step + 1, {"loss": history["loss"][-1],
                                    "accuracy": history["accuracy"][-1],
                                    "elapsed_s": time.perf_counter() - start})
    model.eval()
    with torch.no_grad():   # prototypes from the clips as they are (not the augmented copies)
        emb = np.stack([model.embed(torch.from_numpy(f)[None])[0].numpy()
                        for f in norm[:n_clips]])
    labels = labels[:n_clips]
    protos = np.stack([emb[labels == i].mean(0) if (labels == i).any()
                       else np.zeros(sizes.embed_dim) for i in range(len(keywords))])
    model.prototypes.copy_(torch.from_numpy(protos.astype(np.float32)))
    return Judge(model, tuple(names), tuple(keywords)), history


# --- metrics ----------------------------------------------------------------------------------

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


def fid(a: np.ndarray, b: np.ndarray, eps: float = 1e-6) -> float:
    """Fréchet distance between Gaussians fitted to embeddings a (N, E) and b (M, E)."""
    mu_a, mu_b = a.mean(0), b.mean(0)
    cov_a = np.cov(a, rowvar=False) + eps * np.eye(a.shape[1])
    cov_b = np.cov(b, rowvar=False) + eps * np.eye(b.shape[1])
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
