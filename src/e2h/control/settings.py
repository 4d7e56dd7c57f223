"""The ``control`` config section as typed settings (the schema holds the descriptions and the
same defaults; ``tests/test_settings.py`` keeps the two equal).

Commands build :class:`ControlSettings` once with ``e2h.settings.from_config``; library code takes
the dataclass (or one of its parts). Seeds derive from the config's root seed with
:func:`derive_seed`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from e2h.settings import section

DEFAULT_REWARD_WEIGHTS: dict[str, float] = {
    "joint_pos": 0.30, "joint_vel": 0.05, "keypoints": 0.20, "root": 0.15, "action_rate": 0.05,
    "joint_vel_reg": 0.02, "joint_acc": 0.02, "torque": 0.02}
DEFAULT_REWARD_SCALES: dict[str, float] = {
    "joint_pos": 2.0, "joint_vel": 0.02, "keypoints": 10.0, "root": 10.0, "action_rate": 0.5,
    "joint_vel_reg": 0.005, "joint_acc": 1.0e-5, "torque": 0.5}


@dataclass(frozen=True, kw_only=True)
class EnvSettings:
    """``control.env``: time step (s), action mapping, observation horizon, fall thresholds."""

    sim_dt: float = 0.005
    decimation: int = 4
    action_mode: str = "residual"
    action_scale: float = 0.25
    ref_horizon: tuple[int, ...] = (1, 2, 5)
    velocity_window: int = 10
    fall_height_m: float = 0.55
    max_tilt_deg: float = 60.0
    max_root_error_m: float = 0.6
    max_episode_s: float = 10.0
    init_noise: float = 0.02
    min_remaining_s: float = 0.5
    random_start: bool = True

    @property
    def policy_dt(self) -> float:
        """Seconds per policy step (``sim_dt · decimation``)."""
        return self.sim_dt * int(self.decimation)


@dataclass(frozen=True, kw_only=True)
class RewardSettings:
    """``control.rewards``: weight and scale ``k`` of each term (:mod:`e2h.control.rewards`).

    A mapping that names only some terms keeps the default of the others (term by term, as the
    control stage always read them)."""

    weights: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_REWARD_WEIGHTS))
    scales: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_REWARD_SCALES))

    def __post_init__(self) -> None:
        object.__setattr__(self, "weights", DEFAULT_REWARD_WEIGHTS | dict(self.weights))
        object.__setattr__(self, "scales", DEFAULT_REWARD_SCALES | dict(self.scales))


@dataclass(frozen=True, kw_only=True)
class AmpSettings:
    """``control.amp``: the discriminator and its style reward (:mod:`e2h.control.amp`)."""

    enabled: bool = True
    style_weight: float = 0.3
    hidden: tuple[int, ...] = (256, 256)
    learning_rate: float = 1.0e-4
    grad_penalty: float = 5.0
    replay_size: int = 100000
    batch_size: int = 512
    epochs: int = 2
    weight_decay: float = 1.0e-4


@dataclass(frozen=True, kw_only=True)
class PpoSettings:
    """``control.ppo``: SB3 PPO, the training budget (env steps, wall s) and checkpoints."""

    total_timesteps: int = 20000
    n_envs: int = 2
    n_steps: int = 512
    batch_size: int = 256
    n_epochs: int = 5
    learning_rate: float = 3.0e-4
    gamma: float = 0.95
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    net_arch: tuple[int, ...] = (256, 256)
    log_std_init: float = -1.5
    vec_env: str = "dummy"
    normalize_obs: bool = True
    checkpoint_every: int = 0
    max_wall_s: float | None = None
    resume: bool = False


@dataclass(frozen=True, kw_only=True)
class RandomizationSettings:
    """``control.randomization``: scale ranges (low, high), observation noise, pushes."""

    enabled: bool = False
    friction: tuple[float, float] = (0.7, 1.3)
    mass_scale: tuple[float, float] = (0.9, 1.1)
    motor_strength: tuple[float, float] = (0.9, 1.1)
    kp_scale: tuple[float, float] = (0.9, 1.1)
    obs_noise: float = 0.01
    push_interval_s: float = 4.0
    push_velocity: float = 0.3


@dataclass(frozen=True, kw_only=True)
class FeasibilitySettings:
    """``control.feasibility``: passes, root assist gains, ILC gain (:mod:`.feasibility`)."""

    passes: int = 4
    root_kp: float = 2000.0
    root_kd: float = 200.0
    rot_kp: float = 400.0
    rot_kd: float = 40.0
    ilc_gain: float = 0.5
    fall_margin_s: float = 0.3


@dataclass(frozen=True, kw_only=True)
class PhysicsCheckSettings:
    """``control.physics_check``: the contact QP's friction, the derivative filter (window in
    seconds, polynomial order) and the limits a feasible clip keeps (:mod:`.physics_check`)."""

    friction: float = 1.0
    window_s: float = 0.15
    polyorder: int = 3
    max_torque_ratio: float = 1.0
    max_velocity_ratio: float = 1.0
    max_residual_over_weight: float = 0.03
    max_unsupported_frac: float = 0.05
    max_penetration_cm: float = 2.0
    max_float_cm: float = 2.0
    max_skate_cm_s: float = 5.0


@dataclass(frozen=True, kw_only=True)
class RepairSettings:
    """``control.repair``: the shortest flight kept (s), the pelvis low-pass (s), centre-of-mass
    passes, ZMP margin inside the support polygon (m), largest shift (m), smoothness of the
    shift, the time-scaling factors tried (:mod:`.repair`)."""

    min_flight_s: float = 0.1
    pelvis_smoothing_s: float = 0.2
    pelvis_passes: int = 3
    zmp_margin_m: float = 0.02
    max_shift_m: float = 0.1
    smoothing: float = 0.05
    time_scales: tuple[float, ...] = (1.25, 1.5, 2.0)


@dataclass(frozen=True, kw_only=True)
class OptimiserSettings:
    """``control.optimiser``: the sampling MPC teacher (:mod:`.optimiser`): horizon (s), knots,
    samples and iterations per control step, noise (action units), MPPI temperature, the cost
    weights, the warm start (``inverse_dynamics`` | ``reference``) and which clips it runs on in
    the DAG (``none`` | ``train`` | ``all``: the training clips, or those and the held-out)."""

    horizon_s: float = 0.8
    n_knots: int = 5
    samples: int = 16
    iterations: int = 1
    noise: float = 0.3
    temperature: float = 0.3
    keypoint_weight: float = 100.0
    pelvis_weight: float = 3.0
    orientation_weight: float = 20.0
    joint_weight: float = 1.0
    action_weight: float = 0.05
    action_rate_weight: float = 1.0
    fall_penalty: float = 100.0
    terminal_weight: float = 3.0
    warm_start: str = "inverse_dynamics"
    clips: str = "none"


@dataclass(frozen=True, kw_only=True)
class WbcSettings:
    """``control.wbc``: the whole-body controller (:mod:`.wbc`): PD gains of the desired
    accelerations (1/s², critically damped), the centre-of-mass gain and the support margin (m),
    the weights of its least-squares rows, the no-slip damping and the landing gain (1/s, 1/s²)."""

    root_position_gain: float = 50.0
    root_orientation_gain: float = 100.0
    joint_gain: float = 100.0
    com_gain: float = 50.0
    support_margin_m: float = 0.02
    dynamics_weight: float = 1000.0
    contact_weight: float = 30.0
    contact_damping: float = 20.0
    landing_gain: float = 100.0
    landing_weight: float = 10.0
    com_weight: float = 10.0
    root_position_weight: float = 0.1
    root_orientation_weight: float = 30.0
    joint_weight: float = 1.0
    stance_leg_weight: float = 0.05
    effort_weight: float = 0.3
    regularisation: float = 1.0e-3


@dataclass(frozen=True, kw_only=True)
class DistillSettings:
    """``control.distill``: behaviour cloning, DAgger with the optimiser as teacher, PPO (+ AMP)
    fine-tuning (:mod:`.distill`; with ``control.policy: distill``)."""

    bc_epochs: int = 30
    bc_lr: float = 1.0e-3
    bc_batch: int = 256
    dagger_rounds: int = 3
    dagger_episodes: int = 2
    dagger_epochs: int = 10
    dagger_beta: float = 0.5
    dagger_max_s: float = 1.5
    fail_weight: float = 2.0
    max_tilt_deg: float = 40.0
    max_root_error_m: float = 0.3
    log_std_init: float = -2.0
    finetune_timesteps: int = 20000
    finetune_lr: float = 1.0e-4


@dataclass(frozen=True, kw_only=True)
class EvalSettings:
    """``control.eval``: episodes per clip and controller, randomisation on or off, whether
    the whole-body controller (:mod:`.wbc`) is evaluated beside the replay and the policy."""

    episodes: int = 2
    randomize: bool = True
    wbc: bool = True


@dataclass(frozen=True, kw_only=True)
class RenderSettings:
    """``control.render``: frame size (px), GIF rate (fps), longest render (s)."""

    width: int = 320
    height: int = 240
    fps: int = 25
    max_seconds: float = 4.0


@section("control")
@dataclass(frozen=True, kw_only=True)
class ControlSettings:
    """``control``: which policies run on which clips, and every part of their training."""

    policy: str = "release"
    controller: str = "policy"
    release_dir: str | None = None
    keywords: tuple[str, ...] | None = None
    per_keyword: bool = False
    train_variations: tuple[int, ...] = (0,)
    eval_variations: tuple[int, ...] = (1,)
    env: EnvSettings = field(default_factory=EnvSettings)
    rewards: RewardSettings = field(default_factory=RewardSettings)
    amp: AmpSettings = field(default_factory=AmpSettings)
    ppo: PpoSettings = field(default_factory=PpoSettings)
    randomization: RandomizationSettings = field(default_factory=RandomizationSettings)
    feasibility: FeasibilitySettings = field(default_factory=FeasibilitySettings)
    physics_check: PhysicsCheckSettings = field(default_factory=PhysicsCheckSettings)
    repair: RepairSettings = field(default_factory=RepairSettings)
    optimiser: OptimiserSettings = field(default_factory=OptimiserSettings)
    wbc: WbcSettings = field(default_factory=WbcSettings)
    distill: DistillSettings = field(default_factory=DistillSettings)
    eval: EvalSettings = field(default_factory=EvalSettings)
    render: RenderSettings = field(default_factory=RenderSettings)


def derive_seed(seed: int, *salt: int) -> int:
    """A seed derived from the config's root ``seed`` and integer salts (stable across runs)."""
    return int(np.random.SeedSequence([int(seed), *salt]).generate_state(1)[0])
