"""The physics check: validated on the simulator's own servo trajectory (torques vs MuJoCo's
actuator forces), its contact QP's constraints, its derivatives, and its verdicts on motions
that are known to be infeasible."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from e2h.control.contact_qp import solve_contacts
from e2h.control.physics_check import check_clip, check_trajectory, summarize
from e2h.control.settings import PhysicsCheckSettings
from e2h.control.validation import servo_trajectory, validate_check
from e2h.robot.dynamics import InverseDynamics, polynomial_derivatives, trajectory_derivatives
from e2h.robot.model import RobotModel
from e2h.robot.spec import tienkung_lite


@pytest.fixture(scope="module")
def robot():
    return RobotModel.load(tienkung_lite(), 0.005)


@pytest.fixture(scope="module")
def recorded(robot):
    return servo_trajectory(robot)


def test_check_reproduces_the_simulators_actuator_forces(robot, recorded):
    """Stand, squat, weight shift executed by MuJoCo's servos: the check's joint torques (from
    the recorded qpos and contacts only) match the actuator forces within 10 % of the peak."""
    assert recorded.qpos[:, 2].min() > 0.7            # it did not fall: a valid comparison
    assert recorded.contacts.all()
    result = validate_check(robot, PhysicsCheckSettings(), recorded)
    assert result["peak_nm"] > 30.0                   # the knees carry the squat
    assert result["rms_over_peak"] <= 0.10
    assert result["feasible"], result["diagnosis"]


def test_wrong_contacts_or_timing_are_caught(robot, recorded):
    idyn = InverseDynamics(robot)
    settings = PhysicsCheckSettings()
    # only the left foot may push: it cannot hold a body whose weight is between the feet
    left = np.zeros_like(recorded.contacts)
    left[:, 0] = True
    check = check_trajectory(idyn, recorded.qpos, recorded.fps, left, settings)
    row = summarize(check, left, robot, idyn.weight, settings)
    assert not row["feasible"] and row["unsupported_frac"] > 0.5
    assert row["zmp_outside_frac"] > 0.5
    # no contact at all: the whole weight is unsupported
    none = np.zeros_like(recorded.contacts)
    check = check_trajectory(idyn, recorded.qpos, recorded.fps, none, settings)
    assert np.linalg.norm(check.residual[:, 0:3], axis=1).mean() == pytest.approx(
        idyn.weight, rel=0.05)
    # the same motion 15x faster needs more than the motors have
    fast = summarize(check_trajectory(idyn, recorded.qpos, 15 * recorded.fps,
                                      recorded.contacts, settings),
                     recorded.contacts, robot, idyn.weight, settings)
    assert not fast["feasible"] and fast["peak_torque_ratio"] > 1.0


def test_contact_forces_respect_cone_sole_and_sign(robot, recorded):
    idyn = InverseDynamics(robot)
    mu = 0.8
    rng = np.random.default_rng(0)
    qvel, qacc = trajectory_derivatives(idyn.model, recorded.qpos, recorded.fps, 0.15)
    for t in rng.choice(len(recorded.qpos), 10, replace=False):
        # a random extra demand on the base: the QP must still keep every constraint
        b = idyn.generalized_forces(recorded.qpos[t], qvel[t], qacc[t])
        b[0:6] += rng.normal(0, 50, 6)
        soles = idyn.soles()
        sol = solve_contacts(b, soles, np.array([True, True]), mu, robot.effort,
                             robot.joint_dof, idyn.weight)
        f = sol.corner_forces
        assert (f[..., 2] >= -1e-9).all()
        assert (np.abs(f[..., 0]) + np.abs(f[..., 1]) <= mu * f[..., 2] + 1e-6).all()
        for s in range(2):
            lo, hi = soles.corners[s, :, 0:2].min(0), soles.corners[s, :, 0:2].max(0)
            if np.isfinite(sol.cop[s]).all():
                assert (sol.cop[s] >= lo - 1e-6).all() and (sol.cop[s] <= hi + 1e-6).all()
        # what the contacts give plus the residual is the base wrench asked for
        jt = np.einsum("fcxv,fcx->v", soles.jacobians, f)
        np.testing.assert_allclose(jt[0:6] + sol.residual, b[0:6], atol=1e-6)
        np.testing.assert_allclose(sol.joint_torques, b[robot.joint_dof] - jt[robot.joint_dof],
                                   atol=1e-6)


def test_derivatives_are_exact_for_polynomials_and_constant_rotation(robot):
    fps = 30.0
    t = np.arange(40) / fps
    values = np.stack([1 + 2 * t - 3 * t ** 2 + 0.5 * t ** 3, np.sin(0 * t)], axis=1)
    d1, d2 = polynomial_derivatives(values, fps, 0.2, 3)
    np.testing.assert_allclose(d1[:, 0], 2 - 6 * t + 1.5 * t ** 2, atol=1e-8)
    np.testing.assert_allclose(d2[:, 0], -6 + 3 * t, atol=1e-7)
    # a root spinning at 1.5 rad/s about a tilted axis (body frame = world axis here)
    model = robot.model
    axis = np.array([0.3, -0.2, 0.9]) / np.linalg.norm([0.3, -0.2, 0.9])
    qpos = np.repeat(robot.default_qpos()[None], len(t), axis=0)
    for k, tk in enumerate(t):
        mujoco.mju_axisAngle2Quat(qpos[k, 3:7], axis, 1.5 * tk)
    qvel, qacc = trajectory_derivatives(model, qpos, fps, 0.2)
    np.testing.assert_allclose(qvel[:, 3:6], np.tile(1.5 * axis, (len(t), 1)), atol=1e-8)
    np.testing.assert_allclose(qacc[:, 3:6], 0.0, atol=1e-6)


def test_static_gravity_matches_pinocchio(robot):
    """The inverse dynamics on the MuJoCo model equal pinocchio's RNEA on the same MJCF at rest
    (an independent implementation of the rigid-body model)."""
    spec = robot.spec
    pmodel = pin.buildModelFromMJCF(str(spec.mjcf))
    pdata = pmodel.createData()
    names = list(pmodel.names)
    v_idx = [pmodel.joints[names.index(j)].idx_v for j in spec.joints]
    q_idx = [pmodel.joints[names.index(j)].idx_q for j in spec.joints]
    idyn = InverseDynamics(robot)
    rng = np.random.default_rng(1)
    for _ in range(3):
        qpos = robot.default_qpos()
        quat = rng.normal(size=4)
        qpos[3:7] = quat / np.linalg.norm(quat)
        qpos[robot.joint_qpos] += rng.uniform(-0.3, 0.3, robot.n_joints)
        b = idyn.generalized_forces(qpos, np.zeros(robot.model.nv), np.zeros(robot.model.nv))
        q = pin.neutral(pmodel)
        q[0:3], q[3:7] = qpos[0:3], qpos[[4, 5, 6, 3]]
        q[q_idx] = qpos[robot.joint_qpos]
        zero = np.zeros(pmodel.nv)
        tau = pin.rnea(pmodel, pdata, q, zero, zero)
        np.testing.assert_allclose(b[robot.joint_dof], tau[v_idx], atol=1e-6)
        assert np.linalg.norm(b[0:3]) == pytest.approx(idyn.weight, rel=1e-6)


def test_clip_verdicts(robot, tmp_path, clip_writer):
    idyn = InverseDynamics(robot)
    settings = PhysicsCheckSettings()
    ok = check_clip(clip_writer(tmp_path / "wave_00.npz", seconds=2.0, arm_amplitude=0.4),
                    idyn, settings)
    assert ok["feasible"], ok["diagnosis"]
    assert ok["unsupported_frac"] == 0.0 and ok["flight_frac"] == 0.0
    air = check_clip(clip_writer(tmp_path / "air_00.npz", seconds=1.0, lift=0.3,
                                 contacts=False), idyn, settings)
    assert not air["feasible"] and air["unsupported_frac"] == 1.0
    floating = check_clip(clip_writer(tmp_path / "float_00.npz", seconds=1.0, lift=0.3),
                          idyn, settings)
    assert not floating["feasible"] and "above the floor" in floating["diagnosis"]
