"""The 24 keyword generators of the synthetic motion library: ``(body, t seconds, variation)``
→ joint-angle profiles on :class:`~e2h.synth.body.Body` (angles in degrees, anatomical terms).

| keyword | how it is made |
| --- | --- |
| walking | hips ±25° antiphase, swing knee 50°, counter arm swing; speed from the stance leg |
| running | 1.4 Hz, hips ±38°, swing knee 95°, arms bent 90°, 10° lean, 2 flights per cycle |
| jumping | countermovement: crouch (hip 60°, knee 90°), arms swing up, 0.2 m flight |
| dancing | step-touch side to side: alternating hip abduction, knee bounce, arms waving |
| battle | boxing stance, knees 25°, guard, alternating jabs with torso twist and bounce |
| cowboy | wide "horse-riding" stance (hip abd 20°, knees 40°) bouncing, lasso arm overhead |
| turning | small in-place steps while the root yaw turns 90° (style 1: 180°) over the clip |
| waving | one arm raised (abd 110°), elbow oscillating 40–90° at 2 Hz (mirror: other arm) |
| kicking | front kick: hip 0→80°, knee 90°→10° snap and back, guard arms; stance knee 10° |
| squatting | hips 0→90°, knees 0→110°, ankles 30° dorsiflexion, arms forward 80° for balance |
| sitting | sit down on an implied chair (hip 90°, knee 90°, lean 15°) and stand up again |
| clapping | arms forward 75°, horizontal adduction 0→17° at 2 Hz, elbows 35° |
| punching | staggered stance, alternating straight punches (shoulder 85°, elbow 110°→10°) |
| throwing | overhand: wind-up (abd 90°, elbow 90°, twist back), forward swing, trunk flexion |
| crawling | hands and knees: trunk pitched 80°, hips and shoulders ~90°, diagonal pairs alternate |
| climbing | ladder mime: alternate overhead reach-and-pull (shoulder 170°→100°), knee lift |
| swimming | front-crawl arms (shoulder −40°…180°, abducted on recovery), 20° trunk lean |
| bowing | trunk flexion 0→60° over the spine, hips 30°, neck 10°, hold, return |
| stretching | arms overhead with side bends ±25° (style 1: forward fold, trunk 50° + hips 50°) |
| skipping | step-hop: high swing knee (hip 60°), small 8 cm flight each step |
| hopping | one-leg hops on the stance leg (other knee 80° up), 10 cm flights (style 1: forward) |
| marching | high knees in place: hips 0→70°, knees 0→80°, bent arms swinging ±40° |
| spinning | fast turn on the spot (yaw 360° per 1.5–2 s), arms out 80°, small pivot steps |
| lunging | step forward (lift, plant), lunge down (front knee 80°, rear knee 80°), step back |

Variations (per clip, from the config seed): speed ×[0.8, 1.25], amplitude ×[0.8, 1.15], style
(variation index parity: an alternative form where the table says so, else phase-shifted
arms), mirror (left ↔ right, every other pair of variations), duration ×[0.9, 1.1].
Amplitudes are capped so joints stay in human ranges (:data:`HUMAN_ROTATION_LIMITS_DEG`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from e2h.synth.body import Body, Variation


def _pos(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0)


def _ramp(t: np.ndarray, period: float) -> np.ndarray:
    """0 → 1 → 0 smooth bump repeating every ``period`` s (cosine)."""
    return 0.5 - 0.5 * np.cos(2 * np.pi * t / period)


# --- the 24 generators: (body, t seconds, variation) ------------------------------------------

def _walking(b: Body, t, v: Variation, hip=25.0, knee=50.0, freq=0.9) -> None:
    a, ph = v.amplitude, 2 * np.pi * freq * v.speed * t
    b.hip("left", flex=hip * a * np.sin(ph))
    b.hip("right", flex=-hip * a * np.sin(ph))
    b.knee("left", flex=5 + knee * a * _pos(np.cos(ph)))
    b.knee("right", flex=5 + knee * a * _pos(-np.cos(ph)))
    b.ankle("left", plantar=8 * np.sin(ph))
    b.ankle("right", plantar=-8 * np.sin(ph))
    arm = 20 * a + (8 if v.style else 0)
    b.shoulder("left", flex=-arm * np.sin(ph), abd=10)
    b.shoulder("right", flex=arm * np.sin(ph), abd=10)
    b.elbow("left", 15 + 10 * _pos(-np.sin(ph)))
    b.elbow("right", 15 + 10 * _pos(np.sin(ph)))
    b.spine(twist=4 * np.sin(ph))


def _running(b: Body, t, v: Variation) -> None:
    a, ph = v.amplitude, 2 * np.pi * 1.4 * v.speed * t
    b.hip("left", flex=38 * a * np.sin(ph) + 5)
    b.hip("right", flex=-38 * a * np.sin(ph) + 5)
    b.knee("left", flex=20 + 75 * a * _pos(np.cos(ph)))
    b.knee("right", flex=20 + 75 * a * _pos(-np.cos(ph)))
    b.ankle("left", plantar=10 * np.sin(ph))
    b.ankle("right", plantar=-10 * np.sin(ph))
    b.shoulder("left", flex=-35 * a * np.sin(ph), abd=12)
    b.shoulder("right", flex=35 * a * np.sin(ph), abd=12)
    b.elbow("left", 90)
    b.elbow("right", 90)
    b.pitch[:] = 10
    b.flight[:] = 0.05 * a * _pos(-np.cos(2 * ph))


def _jumping(b: Body, t, v: Variation) -> None:
    period = 1.4 / v.speed
    phase = (t % period) / period
    crouch = np.exp(-((phase - 0.3) / 0.12) ** 2) + np.exp(-((phase - 0.85) / 0.08) ** 2)
    b.hip("left", flex=60 * v.amplitude * crouch)
    b.hip("right", flex=60 * v.amplitude * crouch)
    b.knee("left", flex=5 + 85 * v.amplitude * crouch)
    b.knee("right", flex=5 + 85 * v.amplitude * crouch)
    b.ankle("left", plantar=-25 * crouch)
    b.ankle("right", plantar=-25 * crouch)
    b.spine(flex=20 * crouch)
    swing = np.where(phase < 0.3, -40 * crouch, 150 * np.exp(-((phase - 0.55) / 0.15) ** 2))
    for side in ("left", "right"):
        b.shoulder(side, flex=swing, abd=10)
        b.elbow(side, 20)
    in_air = (phase > 0.45) & (phase < 0.75)
    arc = np.sin(np.pi * (phase - 0.45) / 0.30)
    b.flight[:] = np.where(in_air, 0.2 * v.amplitude * arc, 0.0)
    if v.style:
        b.flight_speed[:] = np.where(in_air, 1.2, 0.0)


def _dancing(b: Body, t, v: Variation) -> None:
    a, ph = v.amplitude, 2 * np.pi * 0.8 * v.speed * t
    b.hip("left", abd=12 * a * _pos(np.sin(ph)), flex=10 * _pos(np.sin(ph)))
    b.hip("right", abd=12 * a * _pos(-np.sin(ph)), flex=10 * _pos(-np.sin(ph)))
    b.knee("left", flex=12 + 25 * _pos(np.sin(ph)) + 8 * _pos(np.sin(2 * ph)))
    b.knee("right", flex=12 + 25 * _pos(-np.sin(ph)) + 8 * _pos(np.sin(2 * ph)))
    b.spine(lateral=10 * a * np.sin(ph), twist=10 * np.sin(ph + v.style))
    b.shoulder("left", flex=30, abd=60 + 60 * a * _pos(np.sin(ph)))
    b.shoulder("right", flex=30, abd=60 + 60 * a * _pos(-np.sin(ph)))
    b.elbow("left", 40 + 30 * np.sin(2 * ph))
    b.elbow("right", 40 - 30 * np.sin(2 * ph))
    b.turn(15 * np.sin(0.5 * ph))


def _guard(b: Body) -> None:
    for side in ("left", "right"):
        b.shoulder(side, flex=50, abd=20, horiz=10)
        b.elbow(side, 115)


def _battle(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 1.5 * v.speed * t
    bounce = 5 * np.sin(2 * ph)
    b.hip("left", flex=25 + bounce)
    b.hip("right", flex=5 + bounce, abd=8)
    b.knee("left", flex=30 + 2 * bounce)
    b.knee("right", flex=30 + 2 * bounce)
    b.ankle("left", plantar=-10)
    b.ankle("right", plantar=-10)
    _guard(b)
    jab_l = _pos(np.sin(ph)) ** 3 * v.amplitude
    jab_r = _pos(-np.sin(ph)) ** 3 * v.amplitude
    b.shoulder("left", flex=50 + 35 * jab_l, abd=20 - 10 * jab_l, horiz=10 + 10 * jab_l)
    b.elbow("left", 115 - 100 * jab_l)
    b.shoulder("right", flex=50 + 35 * jab_r, abd=20 - 10 * jab_r, horiz=10 + 10 * jab_r)
    b.elbow("right", 115 - 100 * jab_r)
    b.spine(flex=10, twist=15 * (jab_r - jab_l))


def _cowboy(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 1.0 * v.speed * t
    bounce = 8 * v.amplitude * _pos(np.sin(2 * ph))
    for side in ("left", "right"):
        b.hip(side, flex=30 + bounce, abd=20, twist=-10)
        b.knee(side, flex=40 + 2 * bounce)
        b.ankle(side, plantar=-15 - 0.8 * bounce)
    b.shoulder("right", flex=150 + 20 * np.sin(ph), abd=30 + 25 * np.cos(ph))
    b.elbow("right", 35 + 15 * np.sin(ph))
    b.shoulder("left", flex=40, abd=15, horiz=15)
    b.elbow("left", 80)
    b.spine(flex=10, lateral=8 * np.sin(2 * ph))


def _turning(b: Body, t, v: Variation) -> None:
    _marching(b, t, Variation(speed=v.speed, amplitude=0.35 * v.amplitude, style=v.style))
    total = 90.0 if v.style == 0 else 180.0
    b.turn(total * np.clip(t / max(t[-1], 1e-6), 0, 1))


def _waving(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 2.0 * v.speed * t
    b.shoulder("right", flex=20, abd=110)
    b.elbow("right", 65 + 25 * v.amplitude * np.sin(ph))
    if v.style:
        b.spine(lateral=-5 * np.sin(0.25 * ph))
    b.neck(flex=-5)


def _kicking(b: Body, t, v: Variation) -> None:
    period = 1.6 / v.speed
    phase = (t % period) / period
    chamber = np.exp(-((phase - 0.45) / 0.15) ** 2)
    snap = np.exp(-((phase - 0.5) / 0.06) ** 2)
    b.hip("right", flex=85 * v.amplitude * chamber)
    b.knee("right", flex=10 + 90 * chamber * (1 - 0.9 * snap))
    b.ankle("right", plantar=20 * chamber)
    b.knee("left", flex=10)
    b.hip("left", flex=5)
    b.spine(flex=-10 * chamber)
    _guard(b)


def _squatting(b: Body, t, v: Variation) -> None:
    depth = v.amplitude * _ramp(t, 2.6 / v.speed)
    for side in ("left", "right"):
        b.hip(side, flex=90 * depth, abd=10)
        b.knee(side, flex=110 * depth)
        b.ankle(side, plantar=-30 * depth)
        b.shoulder(side, flex=80 * depth, abd=10)
    b.spine(flex=25 * depth)


def _sitting(b: Body, t, v: Variation) -> None:
    period = 3.5 / v.speed
    phase = (t % period) / period
    down = np.clip(1.6 * np.sin(np.pi * phase), 0, 1)
    for side in ("left", "right"):
        b.hip(side, flex=90 * down, abd=5)
        b.knee(side, flex=90 * down)
        b.ankle(side, plantar=-5 * down)
        b.shoulder(side, flex=15 * down + (20 if v.style else 0), abd=10)
        b.elbow(side, 20 + 30 * down)
    b.spine(flex=15 * down * v.amplitude)


def _clapping(b: Body, t, v: Variation) -> None:
    together = _pos(np.sin(2 * np.pi * 2.0 * v.speed * t)) ** 0.5
    for side in ("left", "right"):
        b.shoulder(side, flex=75 * v.amplitude, abd=0, horiz=17 * together)
        b.elbow(side, 35)


def _punching(b: Body, t, v: Variation) -> None:
    _battle(b, t, Variation(speed=0.7 * v.speed, amplitude=v.amplitude))
    b.hip("left", flex=20)
    b.hip("right", flex=-10, abd=5)
    b.knee("left", flex=20)
    b.knee("right", flex=15)


def _throwing(b: Body, t, v: Variation) -> None:
    period = 2.0 / v.speed
    phase = (t % period) / period
    wind = np.exp(-((phase - 0.35) / 0.12) ** 2)
    release = np.exp(-((phase - 0.6) / 0.08) ** 2)
    b.hip("left", flex=20)
    b.hip("right", flex=-10)
    b.knee("left", flex=15 + 10 * release)
    b.knee("right", flex=10)
    b.shoulder("right", flex=40 + 120 * wind * v.amplitude + 30 * release, abd=20 + 50 * wind)
    b.elbow("right", 20 + 80 * wind)
    b.shoulder("left", flex=50 * wind, abd=20)
    b.elbow("left", 30)
    b.spine(flex=-5 * wind + 25 * release, twist=-25 * wind + 25 * release)


def _crawling(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 0.6 * v.speed * t
    b.contacts = ("knee", "wrist", "ankle", "foot")
    b.pitch[:] = 80
    a = 10 * v.amplitude
    b.hip("left", flex=80 + a * np.sin(ph), abd=5)
    b.hip("right", flex=80 - a * np.sin(ph), abd=5)
    b.knee("left", flex=95)
    b.knee("right", flex=95)
    b.ankle("left", plantar=40)
    b.ankle("right", plantar=40)
    b.shoulder("left", flex=80 - a * np.sin(ph), abd=5)
    b.shoulder("right", flex=80 + a * np.sin(ph), abd=5)
    b.elbow("left", 5 + 20 * _pos(np.cos(ph + np.pi)))
    b.elbow("right", 5 + 20 * _pos(np.cos(ph)))
    b.neck(flex=-35)


def _climbing(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 0.6 * v.speed * t
    reach_l, reach_r = _pos(np.sin(ph)), _pos(-np.sin(ph))
    b.shoulder("left", flex=100 + 70 * reach_l, abd=15)
    b.shoulder("right", flex=100 + 70 * reach_r, abd=15)
    b.elbow("left", 90 - 60 * reach_l)
    b.elbow("right", 90 - 60 * reach_r)
    b.hip("right", flex=70 * v.amplitude * reach_l)
    b.knee("right", flex=5 + 85 * reach_l)
    b.hip("left", flex=70 * v.amplitude * reach_r)
    b.knee("left", flex=5 + 85 * reach_r)


def _swimming(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 0.7 * v.speed * t
    b.pitch[:] = 20
    for side, shift in (("left", 0.0), ("right", np.pi)):
        stroke = np.sin(ph + shift)
        b.shoulder(side, flex=70 + 105 * v.amplitude * stroke,
                   abd=20 + 30 * _pos(-np.cos(ph + shift)))
        b.elbow(side, 20 + 40 * _pos(np.cos(ph + shift)))
    b.spine(twist=10 * np.sin(ph))
    for side in ("left", "right"):
        b.hip(side, flex=-20)
        b.knee(side, flex=10)


def _bowing(b: Body, t, v: Variation) -> None:
    period = 3.0 / v.speed
    depth = np.clip(1.5 * _ramp(t, period), 0, 1) * v.amplitude
    b.spine(flex=60 * depth)
    for side in ("left", "right"):
        b.hip(side, flex=30 * depth)
        b.shoulder(side, flex=10 * depth if not v.style else 40 * depth, abd=5)
    b.neck(flex=10 * depth)


def _stretching(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 0.3 * v.speed * t
    if v.style == 0:
        for side in ("left", "right"):
            b.shoulder(side, flex=170, abd=5)
            b.elbow(side, 10)
        b.spine(lateral=25 * v.amplitude * np.sin(ph))
    else:
        fold = _ramp(t, 1 / (0.3 * v.speed)) * v.amplitude
        b.spine(flex=50 * fold)
        for side in ("left", "right"):
            b.hip(side, flex=50 * fold)
            b.shoulder(side, flex=170 - 110 * fold, abd=5)


def _skipping(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 0.9 * v.speed * t
    b.hip("left", flex=60 * v.amplitude * _pos(np.sin(ph)) - 10 * _pos(-np.sin(ph)))
    b.hip("right", flex=60 * v.amplitude * _pos(-np.sin(ph)) - 10 * _pos(np.sin(ph)))
    b.knee("left", flex=10 + 80 * _pos(np.sin(ph)))
    b.knee("right", flex=10 + 80 * _pos(-np.sin(ph)))
    b.shoulder("left", flex=-45 * np.sin(ph), abd=15)
    b.shoulder("right", flex=45 * np.sin(ph), abd=15)
    b.elbow("left", 70)
    b.elbow("right", 70)
    b.flight[:] = 0.08 * _pos(np.sin(2 * ph)) ** 2
    b.flight_speed[:] = 1.0


def _hopping(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 1.8 * v.speed * t
    b.hip("right", flex=30)
    b.knee("right", flex=80)
    crouch = _pos(np.cos(ph))
    b.hip("left", flex=10 + 20 * crouch)
    b.knee("left", flex=10 + 30 * crouch)
    b.ankle("left", plantar=-10 * crouch)
    b.shoulder("left", flex=20 + 20 * np.sin(ph), abd=30)
    b.shoulder("right", flex=20 - 20 * np.sin(ph), abd=30)
    b.flight[:] = 0.1 * v.amplitude * _pos(-np.cos(ph)) ** 2
    if v.style:
        b.flight_speed[:] = 0.6


def _marching(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 0.9 * v.speed * t
    a = v.amplitude
    b.hip("left", flex=70 * a * _pos(np.sin(ph)))
    b.hip("right", flex=70 * a * _pos(-np.sin(ph)))
    b.knee("left", flex=5 + 80 * a * _pos(np.sin(ph)))
    b.knee("right", flex=5 + 80 * a * _pos(-np.sin(ph)))
    b.ankle("left", plantar=15 * _pos(np.sin(ph)))
    b.ankle("right", plantar=15 * _pos(-np.sin(ph)))
    b.shoulder("left", flex=-40 * a * np.sin(ph), abd=10)
    b.shoulder("right", flex=40 * a * np.sin(ph), abd=10)
    b.elbow("left", 90)
    b.elbow("right", 90)


def _spinning(b: Body, t, v: Variation) -> None:
    _marching(b, t, Variation(speed=1.6 * v.speed, amplitude=0.6, style=v.style))
    for side in ("left", "right"):
        b.shoulder(side, flex=0, abd=80 * v.amplitude)
        b.elbow(side, 10)
    b.turn(360.0 * t / (1.8 / v.speed))


def _lunging(b: Body, t, v: Variation) -> None:
    period = 3.0 / v.speed
    phase = (t % period) / period
    lift = np.exp(-((phase - 0.15) / 0.07) ** 2) + np.exp(-((phase - 0.85) / 0.07) ** 2)
    out = np.clip(np.sin(np.pi * np.clip((phase - 0.15) / 0.7, 0, 1)) * 1.4, 0, 1)
    low = np.clip(np.sin(np.pi * np.clip((phase - 0.3) / 0.4, 0, 1)), 0, 1) * v.amplitude
    b.hip("right", flex=40 * lift + 35 * out + 25 * low)
    b.knee("right", flex=60 * lift + 10 * out + 70 * low)
    b.ankle("right", plantar=-10 * low)
    b.hip("left", flex=-15 * out - 5 * low)
    b.knee("left", flex=5 + 75 * low)
    b.ankle("left", plantar=30 * low)
    for side in ("left", "right"):
        b.shoulder(side, flex=10, abd=20)


GENERATORS: dict[str, Callable[[Body, np.ndarray, Variation], None]] = {
    "running": _running, "jumping": _jumping, "dancing": _dancing, "battle": _battle,
    "cowboy": _cowboy, "walking": _walking, "waving": _waving, "kicking": _kicking,
    "squatting": _squatting, "turning": _turning, "sitting": _sitting, "clapping": _clapping,
    "punching": _punching, "throwing": _throwing, "crawling": _crawling, "climbing": _climbing,
    "swimming": _swimming, "bowing": _bowing, "stretching": _stretching, "skipping": _skipping,
    "hopping": _hopping, "marching": _marching, "spinning": _spinning, "lunging": _lunging,
}

