"""Inverse dynamics along a motion with Pinocchio (SPEC §2, Eq 2.11 / 6.2): the joint torques
τ_ID = M(q) q̈ + c(q, q̇) + g(q) - Σ J_pᵀ F_p - τ_passive(q, q̇) that muscles and thorax contacts
must supply, with an optional load held in the hand and optional external point forces;
τ_passive are the moments of the joint stops (`shoulder_mj.model.passive`).

The hand load is a point mass at `hand_point`: 8 cm distal to the wrist (the midpoint of RS and
US) along the forearm axis, about the centre of a power grip, 0.4 of the hand length (hand
length ≈ 0.108 H = 0.20 m for the generic subject; Drillis & Contini 1966, as reproduced in
Winter 2009, *Biomechanics and Motor Control of Human Movement*, ch. 4). It acts on the radius
(the hand is lumped into the radius, SPEC §1) with its weight and its inertial force,
F = m_load (g - a_p), a_p the point's acceleration.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.model.definition import BODIES, ShoulderModel
from shoulder_mj.names import COORDINATES
from shoulder_mj.model.passive import passive_moments
from shoulder_mj.model.skeleton import Skeleton

GRAVITY = np.array([0.0, 0.0, -9.81])  # [m/s²], thorax frame (DESIGN.md "Units")
HAND_OFFSET = 0.08  # [m] wrist (RS-US midpoint) to the grip centre, along the forearm
ARM_BODIES = ("humerus", "ulna", "radius")
"""The distal subtree whose Newton–Euler equations give the GH joint reaction (SPEC §2)."""


def hand_point(model: ShoulderModel) -> np.ndarray:
    """Where a hand load acts [m], thorax frame at the reference posture (fixed to the radius):
    the RS-US midpoint moved HAND_OFFSET distally along the radius z axis (EL - US, Eq 2.2)."""
    wrist = 0.5 * (model.landmarks["RS"] + model.landmarks["US"])
    return wrist - HAND_OFFSET * model.frames["radius"].rotation[:, 2]


@dataclass(frozen=True)
class PointLoad:
    """An external force [N] (thorax frame) applied at `point` [m], a point fixed to `body` and
    given in the thorax frame at the reference posture; force of shape (3,) or (n_frames, 3)."""

    body: str
    point: np.ndarray
    force: np.ndarray


@dataclass(frozen=True)
class InverseDynamicsResult:
    """Per-frame inverse dynamics (arrays with n_frames rows; thorax frame, SI units).

    torques: τ_ID (n, 11) [N m], COORDINATES order, net of the passive moments;
    passive_torques: τ_passive (n, 11) [N m] of the joint stops (torques + passive_torques is
    what the rigid-body dynamics needs);
    hand_force: force of the hand load on the radius (n, 3) [N];
    arm_force / arm_moment: the net force [N] and moment about GH [N m] the scapula and the
    muscles must apply to the arm (humerus, ulna, radius) for the motion, i.e. its Newton–Euler
    m a_com - m g - F_external and dH_GH/dt - M_GH(gravity, external) (SPEC §2, JRF);
    gh_position [m]; scapula_rotation / humerus_rotation (n, 3, 3): body axes (columns) in thorax.
    """

    time: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray
    hand_load_kg: float
    torques: np.ndarray
    passive_torques: np.ndarray
    hand_force: np.ndarray
    arm_force: np.ndarray
    arm_moment: np.ndarray
    gh_position: np.ndarray
    scapula_rotation: np.ndarray
    humerus_rotation: np.ndarray

    @property
    def humerothoracic_elevation(self) -> np.ndarray:
        """Angle [rad] between the humeral shaft (GH→HU, -z of the humerus frame) and the
        downward vertical: 0 with the arm hanging, π/2 horizontal."""
        return np.arccos(np.clip(self.humerus_rotation[:, 2, 2], -1.0, 1.0))


def check_motion(time, q, qdot, qddot) -> tuple[np.ndarray, ...]:
    """Validated float copies of a motion: time (n,) [s] strictly increasing, q [rad], q̇
    [rad/s], q̈ [rad/s²] of shape (n, 11) in COORDINATES order, all finite."""
    time = np.array(time, dtype=float)
    if time.ndim != 1 or time.size == 0:
        raise InvalidParameterError(f"time must be a 1-D array of at least one sample [s], got "
                                    f"shape {time.shape}")
    arrays = []
    for name, values in (("q", q), ("qdot", qdot), ("qddot", qddot)):
        values = np.array(values, dtype=float)
        if values.shape != (time.size, len(COORDINATES)):
            raise InvalidParameterError(
                f"{name} has shape {values.shape}; expected ({time.size}, {len(COORDINATES)}): "
                f"one row per time sample, columns {', '.join(COORDINATES)}")
        arrays.append(values)
    for name, values in zip(("time", "q", "qdot", "qddot"), [time, *arrays]):
        bad = np.argwhere(~np.isfinite(values))
        if bad.size:
            raise InvalidParameterError(f"{name} is not finite at frame {bad[0][0]}")
    steps = np.flatnonzero(np.diff(time) <= 0.0)
    if steps.size:
        k = steps[0] + 1
        raise InvalidParameterError(f"time must be strictly increasing: time[{k}] = {time[k]:g} s "
                                    f"≤ time[{k - 1}] = {time[k - 1]:g} s")
    return (time, *arrays)


class InverseDynamics:
    """τ_ID along a motion (SPEC §2) on a copy of the skeleton's Pinocchio model, with a hand
    load [kg] at `hand_point` and external `PointLoad`s."""

    def __init__(self, skeleton: Skeleton, hand_load_kg: float = 0.0,
                 loads: Sequence[PointLoad] = ()):
        if not (np.isfinite(hand_load_kg) and hand_load_kg >= 0.0):
            raise InvalidParameterError(f"hand load must be a mass ≥ 0 kg, got {hand_load_kg!r}")
        model = skeleton.model
        self.skeleton = skeleton
        self.hand_load_kg = float(hand_load_kg)
        self.loads = tuple(self._checked(load) for load in loads)
        self._pin = pin.Model(skeleton.pin_model)  # a copy: the load frames are added to it
        self._pin.gravity.linear = GRAVITY
        reference = self._pin.createData()
        pin.forwardKinematics(self._pin, reference, pin.neutral(self._pin))
        self._body_joint = {b: self._pin.getJointId([c.name for c in model.coordinates
                                                     if c.body == b][-1]) for b in BODIES[1:]}
        self._gh_joint = self._pin.getJointId("gh_plane_of_elevation")
        self._scapula_joint = self._body_joint["scapula"]
        self._humerus_joint = self._body_joint["humerus"]

        def add_frame(name: str, body: str, point: np.ndarray) -> int:
            joint = self._body_joint[body]
            local = reference.oMi[joint].actInv(np.asarray(point, float))
            return self._pin.addFrame(pin.Frame(name, joint, pin.SE3(np.eye(3), local),
                                                pin.FrameType.OP_FRAME))

        self._hand_frame = add_frame("hand_load", "radius", hand_point(model))
        self._load_frames = [add_frame(f"point_load_{i}", load.body, load.point)
                             for i, load in enumerate(self.loads)]
        self._data = self._pin.createData()

    @staticmethod
    def _checked(load: PointLoad) -> PointLoad:
        if load.body not in BODIES[1:]:
            raise InvalidParameterError(f"point load on unknown body '{load.body}'; known: "
                                        + ", ".join(BODIES[1:]))
        point = np.array(load.point, dtype=float)
        force = np.array(load.force, dtype=float)
        if point.shape != (3,) or force.ndim not in (1, 2) or force.shape[-1] != 3:
            raise InvalidParameterError(f"point load on {load.body}: point must have shape (3,) "
                                        f"and force (3,) or (n_frames, 3); got {point.shape} and "
                                        f"{force.shape}")
        return PointLoad(load.body, point, force)

    def _load_forces(self, n: int) -> list[np.ndarray]:
        forces = []
        for load in self.loads:
            if load.force.ndim == 2 and load.force.shape[0] != n:
                raise InvalidParameterError(f"point load on {load.body}: {load.force.shape[0]} "
                                            f"force rows for a motion of {n} frames")
            forces.append(np.broadcast_to(load.force, (n, 3)))
        return forces

    def along(self, time, q, qdot, qddot) -> InverseDynamicsResult:
        """Inverse dynamics at every frame of a motion (arrays as in `check_motion`)."""
        time, q, qdot, qddot = check_motion(time, q, qdot, qddot)
        n = time.size
        loads = self._load_forces(n)
        torques = np.empty((n, len(COORDINATES)))
        hand_force = np.zeros((n, 3))
        arm_force, arm_moment, gh = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
        scapula, humerus = np.empty((n, 3, 3)), np.empty((n, 3, 3))
        model, data, to_pin = self._pin, self._data, self.skeleton.to_pinocchio
        for i in range(n):
            qp, vp, ap = to_pin(q[i]), to_pin(qdot[i]), to_pin(qddot[i])
            pin.forwardKinematics(model, data, qp, vp, ap)
            pin.updateFramePlacements(model, data)
            fext = pin.StdVec_Force()
            fext.extend([pin.Force.Zero() for _ in range(model.njoints)])
            if self.hand_load_kg > 0.0:
                acc = pin.getFrameClassicalAcceleration(model, data, self._hand_frame,
                                                        pin.LOCAL_WORLD_ALIGNED).linear
                hand_force[i] = self.hand_load_kg * (GRAVITY - acc)
                self._apply(fext, self._hand_frame, hand_force[i])
            for frame, force in zip(self._load_frames, loads):
                self._apply(fext, frame, force[i])
            torques[i] = self.skeleton.from_pinocchio(pin.rnea(model, data, qp, vp, ap, fext))
            placement = data.oMi[self._gh_joint]
            arm_force[i] = placement.rotation @ data.f[self._gh_joint].linear
            arm_moment[i] = placement.rotation @ data.f[self._gh_joint].angular
            gh[i] = placement.translation
            scapula[i] = data.oMi[self._scapula_joint].rotation
            humerus[i] = data.oMi[self._humerus_joint].rotation
        passive = passive_moments(self.skeleton.model.joint_stops, q, qdot)
        return InverseDynamicsResult(time, q, qdot, qddot, self.hand_load_kg, torques - passive,
                                     passive, hand_force, arm_force, arm_moment, gh, scapula,
                                     humerus)

    def _apply(self, fext, frame: int, force: np.ndarray) -> None:
        """Add a thorax-frame force at a frame's origin to its joint's external spatial force."""
        joint = self._pin.frames[frame].parentJoint
        point = self._data.oMf[frame].translation
        fext[joint] = fext[joint] + self._data.oMi[joint].actInv(
            pin.Force(force, np.cross(point, force)))
