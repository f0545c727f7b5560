"""Inverse dynamics along a motion (SPEC §2) against MuJoCo, a Pinocchio model with the hand
load built into the radius, the arm's subtree centre of mass and finite differences."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.forward.forward_dynamics import package_dynamics
from shoulder_mj.dynamics.inverse_dynamics import (GRAVITY, InverseDynamics, PointLoad,
                                                   check_motion, hand_point)
from shoulder_mj.names import COORDINATES
from shoulder_mj.model.skeleton import Skeleton


@pytest.fixture(scope="module")
def skeleton(generic_model):
    return Skeleton(generic_model)


def random_motion(seed: int, n: int = 6):
    """Postures inside every range (away from limits), random velocities and accelerations."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-0.4, 0.4, (n, 11))
    q[:, COORDINATES.index("gh_elevation")] = rng.uniform(0.3, 1.5, n)
    q[:, COORDINATES.index("elbow_flexion")] = rng.uniform(0.3, 1.5, n)
    return np.arange(n) * 0.01, q, rng.normal(size=(n, 11)), rng.normal(size=(n, 11))


def test_torques_agree_with_mujoco(skeleton, exported):
    time, q, qdot, qddot = random_motion(0)
    torques = InverseDynamics(skeleton).along(time, q, qdot, qddot).torques
    # the rigid tree: no native equalities, springs, dampers (package_dynamics) or limits
    model = package_dynamics(mujoco.MjModel.from_xml_path(str(exported["mjcf"])))
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT  # TOOLCHAIN.md
    data = mujoco.MjData(model)
    qpos = [model.joint(c).qposadr[0] for c in COORDINATES]
    dof = [model.joint(c).dofadr[0] for c in COORDINATES]
    for i in range(time.size):
        data.qpos[qpos], data.qvel[dof], data.qacc[dof] = q[i], qdot[i], qddot[i]
        mujoco.mj_inverse(model, data)
        armature = model.dof_armature[dof] * qddot[i]  # 1e-6 kg m² on the GH hinges
        np.testing.assert_allclose(torques[i], data.qfrc_inverse[dof] - armature, atol=1e-9)


def test_hand_load_equals_a_point_mass_in_the_radius(generic_model, skeleton):
    """The load's weight and inertial force through the frame Jacobian = a Pinocchio model whose
    radius carries the point mass (a second, independent construction)."""
    time, q, qdot, qddot = random_motion(1)
    loaded = InverseDynamics(skeleton, hand_load_kg=2.0).along(time, q, qdot, qddot).torques
    model = pin.Model(skeleton.pin_model)
    joint = model.getJointId("forearm_pronation")
    reference = model.createData()
    pin.forwardKinematics(model, reference, pin.neutral(model))
    local = reference.oMi[joint].actInv(hand_point(generic_model))
    model.appendBodyToJoint(joint, pin.Inertia(2.0, local, np.zeros((3, 3))), pin.SE3.Identity())
    data = model.createData()
    for i in range(time.size):
        to = skeleton.to_pinocchio
        expected = pin.rnea(model, data, to(q[i]), to(qdot[i]), to(qddot[i]))
        np.testing.assert_allclose(loaded[i], skeleton.from_pinocchio(expected), atol=1e-12)
    unloaded = InverseDynamics(skeleton).along(time, q, qdot, qddot).torques
    assert np.abs(loaded - unloaded).max() > 1.0


def test_hand_point_is_8_cm_beyond_the_wrist(generic_model):
    lm = generic_model.landmarks
    wrist = 0.5 * (lm["RS"] + lm["US"])
    point = hand_point(generic_model)
    assert np.linalg.norm(point - wrist) == pytest.approx(0.08)
    assert point[2] < wrist[2]  # distal, with the arm hanging


def test_hand_force_is_weight_minus_inertia(skeleton):
    """F = m (g - a) with a from second differences of the hand point along a smooth motion."""
    n, step = 5, 1e-3
    time = np.arange(n) * step
    rng = np.random.default_rng(2)
    q0, w, alpha = rng.uniform(-0.3, 0.3, 11), rng.normal(size=11), rng.normal(size=11)
    q = q0 + np.outer(time, w) + 0.5 * np.outer(time**2, alpha)
    qdot = w + np.outer(time, alpha)
    result = InverseDynamics(skeleton, hand_load_kg=3.0).along(time, q, qdot,
                                                               np.tile(alpha, (n, 1)))
    model = pin.Model(skeleton.pin_model)
    data = model.createData()
    joint = model.getJointId("forearm_pronation")
    reference = model.createData()
    pin.forwardKinematics(model, reference, pin.neutral(model))
    local = reference.oMi[joint].actInv(hand_point(skeleton.model))
    positions = []
    for posture in q:
        pin.forwardKinematics(model, data, skeleton.to_pinocchio(posture))
        positions.append(data.oMi[joint].act(local))
    acceleration = (positions[3] - 2 * positions[2] + positions[1]) / step**2
    np.testing.assert_allclose(result.hand_force[2], 3.0 * (GRAVITY - acceleration), atol=1e-4)


def test_arm_force_is_the_subtree_newton_equation(skeleton):
    """arm_force = m_arm (a_com - g) - F_hand, with the arm's centre of mass from Pinocchio's
    subtree centre-of-mass algorithm (not the RNEA backward pass used by the code)."""
    time, q, qdot, qddot = random_motion(3)
    result = InverseDynamics(skeleton, hand_load_kg=1.5).along(time, q, qdot, qddot)
    model, data = skeleton.pin_model, skeleton.pin_model.createData()
    gh = model.getJointId("gh_plane_of_elevation")
    for i in range(time.size):
        to = skeleton.to_pinocchio
        pin.centerOfMass(model, data, to(q[i]), to(qdot[i]), to(qddot[i]), True)
        mass = data.mass[gh]
        acceleration = data.oMi[gh].rotation @ data.acom[gh]  # subtree values are local
        expected = mass * (acceleration - GRAVITY) - result.hand_force[i]
        np.testing.assert_allclose(result.arm_force[i], expected, atol=1e-10)
        assert mass == pytest.approx(sum(skeleton.model.segments[b].mass
                                         for b in ("humerus", "ulna", "radius")))


def test_gh_torques_are_the_arm_moment_on_the_joint_axes(generic_model, skeleton):
    time, q, qdot, qddot = random_motion(4)
    result = InverseDynamics(skeleton).along(time, q, qdot, qddot)
    model, data = skeleton.pin_model, skeleton.pin_model.createData()
    for i in range(time.size):
        pin.forwardKinematics(model, data, skeleton.to_pinocchio(q[i]))
        for c in generic_model.coordinates[6:9]:  # the three GH hinges
            axis = data.oMi[model.getJointId(c.name)].rotation @ c.axis
            assert result.torques[i, COORDINATES.index(c.name)] == pytest.approx(
                axis @ result.arm_moment[i], abs=1e-10)


def test_point_load_matches_hand_load_when_static(generic_model, skeleton):
    time, q, _, _ = random_motion(5)
    zero = np.zeros_like(q)
    mass = 2.5
    load = PointLoad("radius", hand_point(generic_model), mass * GRAVITY)
    with_load = InverseDynamics(skeleton, loads=[load]).along(time, q, zero, zero)
    with_mass = InverseDynamics(skeleton, hand_load_kg=mass).along(time, q, zero, zero)
    np.testing.assert_allclose(with_load.torques, with_mass.torques, atol=1e-12)
    np.testing.assert_allclose(with_load.arm_force, with_mass.arm_force, atol=1e-12)


def test_humerothoracic_elevation(skeleton):
    q = np.zeros((2, 11))
    q[1, COORDINATES.index("gh_elevation")] = np.pi / 2
    result = InverseDynamics(skeleton).along([0.0, 1.0], q, np.zeros_like(q), np.zeros_like(q))
    rest = np.arccos(skeleton.model.frames["humerus"].rotation[2, 2])
    np.testing.assert_allclose(result.humerothoracic_elevation, [rest, np.pi / 2], atol=0.1)
    assert result.humerothoracic_elevation[0] == pytest.approx(rest, abs=1e-9)  # 10-digit URDF


@pytest.mark.parametrize("change, message", [
    (lambda t, q, v, a: (t, q[:-1], v, a), r"q has shape \(3, 11\); expected \(4, 11\)"),
    (lambda t, q, v, a: (t, q, v[:, :10], a), r"qdot has shape \(4, 10\)"),
    (lambda t, q, v, a: (t[::-1], q, v, a), "time must be strictly increasing"),
    (lambda t, q, v, a: (t, q, v, np.where(np.eye(4, 11) > 0, np.nan, a)),
     "qddot is not finite at frame 0"),
])
def test_bad_motions_are_named(change, message):
    motion = (np.arange(4.0), np.zeros((4, 11)), np.zeros((4, 11)), np.zeros((5, 11))[:4])
    with pytest.raises(InvalidParameterError, match=message):
        check_motion(*change(*motion))


def test_bad_loads_are_named(skeleton):
    with pytest.raises(InvalidParameterError, match="hand load must be a mass ≥ 0 kg, got -1"):
        InverseDynamics(skeleton, hand_load_kg=-1.0)
    with pytest.raises(InvalidParameterError, match="unknown body 'hand'; known: clavicle"):
        InverseDynamics(skeleton, loads=[PointLoad("hand", np.zeros(3), np.zeros(3))])
    dynamics = InverseDynamics(skeleton, loads=[PointLoad("radius", np.zeros(3),
                                                          np.zeros((3, 3)))])
    with pytest.raises(InvalidParameterError, match="3 force rows for a motion of 2 frames"):
        dynamics.along([0, 1], np.zeros((2, 11)), np.zeros((2, 11)), np.zeros((2, 11)))
