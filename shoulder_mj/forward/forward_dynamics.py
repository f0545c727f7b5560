"""Forward dynamics of the six-DOF glenohumeral model in MuJoCo (SPEC §6, thesis ch. 3).

The six-DOF export (`MJCF_GH6_FILE`) has slide joints gh_tx, gh_ty, gh_tz along the glenoid axes
in the humerus body, before the three GH hinges. Three pieces make it run (docs/contact.md):

- `ContactForce`: the cartilage contact (`shoulder_mj.forward.contact`) as a MuJoCo passive force,
  installed with `mujoco.set_mjcb_passive` only while its context is open, for one model. MuJoCo
  then evaluates it inside every `mj_forward` (at every stage of RK4), so the integrator sees
  the stiff contact as part of the dynamics rather than a force held over a step. It adds the
  wrench to `qfrc_passive` with `mj_applyFT`, equal and opposite on humerus and scapula at the
  head centre, so only the six GH joints feel it.
- `PrescribedMotion` and computed-torque tracking: prescribed joints (girdle, forearm, and the
  GH rotations unless a controller drives them) get, before each step, the generalized force
  that gives them q̈ = q̈_d + 2λ(q̇_d - q̇) + λ²(q_d - q) (the form of Eq 3.12) given every other
  force, solved through M⁻¹: the free joints (the translations) feel exactly the coupling of the
  prescribed motion, as with a kinematic drive, without overwriting qpos/qvel.
- `Controller`: a protocol for string tensions per step, where the muscle-driven tracking
  controller of Eq 3.10–3.13 (`shoulder_mj.forward.tracking`) plugs in.

Without a contact model (`contact=None`) the same machinery runs the 3-DOF export, an ideal
ball joint. Every recorded sample also holds the string tensions applied over the next step and
the joint reaction: the force the scapula exerts on the humerus through its joints, from
`mj_rnePostConstraint` (`cfrc_int` of the humerus; MuJoCo 4 applies tendon forces along their
paths there), i.e. the ball joint's force, or with the slides the contact force they transmit.
"""

from __future__ import annotations

import gc
import math
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Protocol

import mujoco
import numpy as np
from numba import njit
from scipy.interpolate import CubicSpline

from shoulder_mj.forward import mujoco_c
from shoulder_mj.forward.capsule import CapsuleResult
from shoulder_mj.forward.contact import ContactResult, HumeralHeadContact
from shoulder_mj.forward.contact_kernel import capsule_sums, contact_sums
from shoulder_mj.errors import InputFileError, InvalidParameterError, SolverError
from shoulder_mj.names import COORDINATES
from shoulder_mj.io.storage import Storage
from shoulder_mj.model.mjcf import PLAIN_MUJOCO_LIMITS

if TYPE_CHECKING:
    from shoulder_mj.kinematics.motion import Motion

GH_TRANSLATIONS: tuple[str, ...] = ("gh_tx", "gh_ty", "gh_tz")
GH_HINGES = ("gh_plane_of_elevation", "gh_elevation", "gh_axial_rotation")
PACKAGE_GH_ARMATURE = 1e-6  # [kg m²] the GH hinges' armature in the package's own simulations
NO_CONTACT = ContactResult.untouched()
"""The contact state recorded by a simulation without a contact model (3-DOF ball joint)."""


def package_dynamics(mj_model: mujoco.MjModel) -> mujoco.MjModel:
    """Switch off, in place, what the exported files carry for plain MuJoCo only (issue 13): the
    scapulothoracic tendon equalities and reach limits, the backstops behind the passive stops,
    the girdle springs and dampers, the GH slides' capsule spring and damper, the GH hinges'
    singularity damping, the tension actuators' force-velocity slope (ctrl is then the tension
    at every speed); the GH hinges' armature back to PACKAGE_GH_ARMATURE (the files carry more
    for plain MuJoCo, issue 27); the six-DOF file's `discrete` integrator back to implicitfast
    (model.mjcf INTEGRATOR comment). The package prescribes the girdle and models the cartilage
    contact itself, so its results do not depend on them. Returns the model."""
    mj_model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_EQUALITY
    if mj_model.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE:
        mj_model.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    affine = mj_model.actuator_gaintype == mujoco.mjtGain.mjGAIN_AFFINE
    mj_model.actuator_gainprm[affine, 2] = 0.0
    for i in range(mj_model.ntendon):
        if mj_model.tendon(i).name.endswith(PLAIN_MUJOCO_LIMITS):
            mj_model.tendon_limited[i] = 0
    mj_model.jnt_stiffness[:] = 0.0
    mj_model.dof_damping[:] = 0.0
    return package_armature(mj_model)


def package_armature(mj_model: mujoco.MjModel) -> mujoco.MjModel:
    """The GH hinges' armature, in place, back to PACKAGE_GH_ARMATURE (the files carry more for
    plain MuJoCo, issue 27). Returns the model."""
    for i in range(mj_model.njnt):
        if mj_model.joint(i).name in GH_HINGES:
            mj_model.dof_armature[mj_model.jnt_dofadr[i]] = PACKAGE_GH_ARMATURE
    return mj_model


def welded_model(mjcf_path, free: Sequence[str] = GH_TRANSLATIONS) -> mujoco.MjModel:
    """The MJCF model with every joint but `free` removed (bodies welded to their parents),
    keyframes dropped: e.g. the head translations alone with the rotations locked."""
    try:
        spec = mujoco.MjSpec.from_file(str(mjcf_path))
    except ValueError as exc:
        raise InputFileError(f"{mjcf_path}: cannot read the MJCF model: {exc}") from None
    names = {j.name for j in spec.joints}
    missing = sorted(set(free) - names)
    if missing:
        raise InvalidParameterError(f"{mjcf_path}: no joint {', '.join(missing)}; known: "
                                    + ", ".join(sorted(names)))
    # a backstop or brake (fixed tendons on one joint, `<joint>_backstop`, `<joint>_brake`,
    # `<joint>_backstop_brake`) goes with its joint
    backstops = [t for t in spec.tendons if t.name.endswith(("_backstop", "_brake"))
                 and t.name.removesuffix("_brake").removesuffix("_backstop") not in free]
    for element in [j for j in spec.joints if j.name not in free] + backstops + list(spec.keys):
        spec.delete(element)
    return package_dynamics(spec.compile())


@njit(cache=True, error_model="numpy")
def glenoid_frame_state(xmat: np.ndarray, xaxis: np.ndarray, qpos: np.ndarray, qvel: np.ndarray,
                        index: tuple, glenoid_axes: np.ndarray) -> tuple[np.ndarray, ...]:
    """From MuJoCo's kinematics (xmat, xaxis, qpos, qvel of MjData): the glenoid axes
    (columns, world), and in the glenoid frame the head-centre translation [m], the humerus
    axes, its velocity [m/s] and angular velocity [rad/s] relative to the scapula (the slides
    do not rotate). index = ((scapula, humerus) bodies, the GH hinges, their dofs, the slides'
    qpos and dof addresses) (`ContactForce`)."""
    bodies, hinges, hinge_dof, slide_qpos, slide_dof = index
    scapula, humerus = bodies[0], bodies[1]
    axes, rotation = np.zeros((3, 3)), np.zeros((3, 3))
    spin, omega = np.zeros(3), np.zeros(3)
    for r in range(3):
        for c in range(3):
            for k in range(3):
                axes[r, c] += xmat[scapula, 3 * r + k] * glenoid_axes[k, c]
        for k in range(hinges.size):
            spin[r] += qvel[hinge_dof[k]] * xaxis[hinges[k], r]
    for r in range(3):
        for c in range(3):
            for k in range(3):
                rotation[r, c] += axes[k, r] * xmat[humerus, 3 * k + c]
            omega[r] += spin[c] * axes[c, r]
    translation, velocity = np.empty(3), np.empty(3)
    for r in range(3):
        translation[r], velocity[r] = qpos[slide_qpos[r]], qvel[slide_dof[r]]
    return axes, translation, rotation, velocity, omega


@njit(cache=True, error_model="numpy")
def contact_wrench(xmat: np.ndarray, xaxis: np.ndarray, qpos: np.ndarray, qvel: np.ndarray,
                   index: tuple, glenoid_axes: np.ndarray, surface: tuple,
                   constants: tuple, capsule: tuple) -> tuple:
    """One evaluation of the GH contact from MuJoCo's kinematics (`glenoid_frame_state`): the
    cartilage and labrum (`contact_kernel.contact_sums`, surface and constants as
    `HumeralHeadContact.kernel_surface`, `kernel_constants`) and the capsule strings
    (`contact_kernel.capsule_sums`, `HumeralHeadContact.kernel_capsule`). Returns the wrench on
    the humerus at the head centre, world frame (force [N], moment [N m]), the sums and status
    of contact_sums, the capsule's values, and whether the translation and velocity were
    finite (nothing is evaluated otherwise)."""
    axes, translation, rotation, velocity, omega = glenoid_frame_state(xmat, xaxis, qpos, qvel,
                                                                       index, glenoid_axes)
    wrench = np.zeros(6)
    for r in range(3):
        if not (math.isfinite(translation[r]) and math.isfinite(velocity[r])):
            return wrench, np.zeros(35), 0, np.zeros(7), False
    strings = capsule_sums(capsule[0], capsule[1], capsule[2], capsule[3], capsule[4],
                           translation, velocity, capsule[5])
    center = translation - constants[9]  # from the glenoid-sphere centre
    values, status = contact_sums(surface, rotation, center, velocity, omega, constants, True)
    passive, moment = strings[:3].copy(), np.zeros(3)  # the capsule acts at the head centre
    if status == 2:
        passive = values[:3] + strings[:3]
        moment = values[32:35]
    for r in range(3):
        for k in range(3):
            wrench[r] += axes[r, k] * passive[k]
            wrench[3 + r] += axes[r, k] * moment[k]
    return wrench, values, status, strings, True


@njit(cache=True, error_model="numpy")
def apply_contact(model: int, data: int, arrays: tuple, index: tuple, glenoid_axes: np.ndarray,
                  surface: tuple, constants: tuple, capsule: tuple, latest: tuple) -> bool:
    """`contact_wrench` from MjData's `arrays` (xmat, xaxis, qpos, qvel, xpos, qfrc_passive)
    added to qfrc_passive with MuJoCo's mj_applyFT at the head centre (humerus +, scapula -;
    `model`, `data`: the C pointers, `mujoco_c`); the kernel's values, status and capsule
    values into `latest` (arrays of 35, 1, 7). False, and nothing applied, where the GH
    translation or velocity is not finite."""
    xmat, xaxis, qpos, qvel, xpos, passive = arrays
    wrench, values, status, strings, finite = contact_wrench(
        xmat, xaxis, qpos, qvel, index, glenoid_axes, surface, constants, capsule)
    if not finite:
        return False
    humerus, scapula = index[0][1], index[0][0]
    center, opposite = xpos[humerus].copy(), -wrench
    mujoco_c.mj_applyFT(model, data, wrench.ctypes.data, wrench[3:].ctypes.data,
                        center.ctypes.data, humerus, passive.ctypes.data)
    mujoco_c.mj_applyFT(model, data, opposite.ctypes.data, opposite[3:].ctypes.data,
                        center.ctypes.data, scapula, passive.ctypes.data)
    latest[0][:] = values
    latest[1][0] = status
    latest[2][:] = strings
    return True


@njit(cache=True, error_model="numpy")
def accelerate(model: int, data: int) -> None:
    """MuJoCo's actuation, acceleration and constraint stages (C pointers, `mujoco_c`)."""
    mujoco_c.mj_fwdActuation(model, data)
    mujoco_c.mj_fwdAcceleration(model, data)
    mujoco_c.mj_fwdConstraint(model, data)


@njit(cache=True, error_model="numpy")
def step_start(model: int, data: int, applied: np.ndarray, prescribed_dof: np.ndarray,
               contact: tuple | None) -> bool:
    """`ForwardSimulation._forward` without RK4: zero torque on the prescribed joints,
    mj_step1, the contact (`apply_contact`, contact = its arguments after the pointers, or None
    without a contact model) and the accelerations. False where the contact found a
    non-finite state."""
    for dof in prescribed_dof:
        applied[dof] = 0.0
    mujoco_c.mj_step1(model, data)
    if contact is not None:
        if not apply_contact(model, data, *contact):
            return False
    accelerate(model, data)
    return True


@njit(cache=True, error_model="numpy")
def prescribed_torque(model: int, data: int, recompute: bool, inverse_rows: np.ndarray,
                      unit_rows: np.ndarray, dofs: np.ndarray, qpos: np.ndarray,
                      qvel: np.ndarray, qpos_index: np.ndarray, qacc: np.ndarray,
                      applied: np.ndarray, pieces: np.ndarray, breaks: np.ndarray, t: float,
                      rate: float, timestep: float) -> None:
    """The prescribed joints' computed torque into `applied` (qfrc_applied): the
    accelerations recomputed first if `recompute` (new tensions), the rows `dofs` of M⁻¹ by
    mj_solveM, then `computed_torque`."""
    if recompute:
        accelerate(model, data)
    mujoco_c.mj_solveM(model, data, inverse_rows.ctypes.data, unit_rows.ctypes.data, dofs.size)
    torque = computed_torque(inverse_rows, dofs, qpos, qvel, qpos_index, qacc, pieces, breaks,
                             t, rate, timestep)
    for i in range(dofs.size):
        applied[dofs[i]] = torque[i]


def _joint_id(mj_model: mujoco.MjModel, name: str, what: str) -> int:
    joint = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, name)
    if joint < 0:
        known = ", ".join(mj_model.joint(i).name for i in range(mj_model.njnt))
        raise InvalidParameterError(f"{what}: the MuJoCo model has no joint '{name}' (known: "
                                    f"{known}); the six-DOF GH export is shoulder_elbow_gh6.xml")
    return joint


class ContactForce:
    """The GH contact (cartilage, labrum and capsule) as a passive force of one MuJoCo model
    (SPEC §6, Eq 3.4–3.5).

    Use as a context manager: `mujoco.set_mjcb_passive` is process-wide, so it is installed on
    entry (refused if another callback is installed) and reset to None on exit, also after an
    error. The callback acts only on this model. `last` holds the latest evaluation.
    """

    def __init__(self, mj_model: mujoco.MjModel, contact: HumeralHeadContact):
        self.mj_model = package_dynamics(mj_model)  # the contact replaces the capsule spring
        self.contact = contact
        slides = [_joint_id(mj_model, n, "contact") for n in GH_TRANSLATIONS]
        self.humerus = int(mj_model.jnt_bodyid[slides[0]])
        self.scapula = int(mj_model.body_parentid[self.humerus])
        self.slide_qpos = mj_model.jnt_qposadr[slides]
        self.slide_dof = mj_model.jnt_dofadr[slides]
        hinges = [j for j in range(mj_model.njnt) if mj_model.jnt_bodyid[j] == self.humerus
                  and mj_model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
        self.hinges = np.array(hinges, dtype=int)
        self.hinge_dof = mj_model.jnt_dofadr[self.hinges]
        body_rotation = np.empty(9)
        mujoco.mju_quat2Mat(body_rotation, mj_model.body_quat[self.humerus])
        # glenoid axes (columns) in the scapula body frame: the slide axes, humerus -> scapula
        self.glenoid_axes = body_rotation.reshape(3, 3) @ mj_model.jnt_axis[slides].T
        if not np.allclose(self.glenoid_axes.T @ self.glenoid_axes, np.eye(3), atol=1e-9):
            raise InvalidParameterError("contact: the axes of gh_tx, gh_ty, gh_tz are not "
                                        "orthonormal; they must be the glenoid axes")
        self._installed = False
        self._index = (np.array([self.scapula, self.humerus]), self.hinges.astype(np.intp),
                       self.hinge_dof.astype(np.intp), self.slide_qpos.astype(np.intp),
                       self.slide_dof.astype(np.intp))
        self._latest = (np.zeros(35), np.zeros(1, dtype=np.intp), np.zeros(7))
        self._evaluated = False  # `_latest` holds an evaluation
        self._bound: tuple = (None, None)  # (data, the compiled call's arguments for it)

    @property
    def last(self) -> ContactResult | None:
        """The latest evaluation (None before the first)."""
        if not self._evaluated:
            return None
        values, status, capsule = (latest.copy() for latest in self._latest)
        return self.contact.result(values, int(status[0]), CapsuleResult(
            capsule[:3], float(capsule[3]), float(capsule[4]), int(capsule[5]),
            float(capsule[6])))

    def glenoid_state(self, data: mujoco.MjData) -> tuple[np.ndarray, ...]:
        """Head-centre translation [m], humerus axes, velocity [m/s] and angular velocity
        [rad/s] relative to the scapula, in the glenoid frame (after MuJoCo's kinematics)."""
        return glenoid_frame_state(data.xmat, data.xaxis, data.qpos, data.qvel, self._index,
                                   self.glenoid_axes)[1:]

    def arguments(self, data: mujoco.MjData) -> tuple:
        """`apply_contact`'s arguments after the C pointers, for `data` (its arrays' views,
        made once per data)."""
        if self._bound[0] is not data:
            c = self.contact
            arrays = (data.xmat, data.xaxis, data.qpos, data.qvel, data.xpos, data.qfrc_passive)
            self._bound = data, (arrays, self._index, self.glenoid_axes, c.kernel_surface,
                                 c.kernel_constants, c.kernel_capsule, self._latest)
        return self._bound[1]

    def apply(self, data: mujoco.MjData) -> None:
        """Evaluate the contact (`contact_wrench`) and add its wrench to data.qfrc_passive
        (humerus +, scapula -); `last` has the evaluation."""
        finite = apply_contact(*mujoco_c.addresses(self.mj_model, data), *self.arguments(data))
        self.check(finite, data)

    def check(self, finite: bool, data: mujoco.MjData) -> None:
        """Raise the SolverError of an evaluation that found a non-finite state, or record
        that `last` holds the evaluation."""
        if not finite:
            raise SolverError(f"contact at t = {data.time:.6g} s: non-finite GH translation "
                              f"{data.qpos[self.slide_qpos]} m or velocity "
                              f"{data.qvel[self.slide_dof]} m/s")
        self._evaluated = True

    def _passive(self, mj_model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if mj_model is self.mj_model:
            self.apply(data)

    def __enter__(self) -> ContactForce:
        if mujoco.get_mjcb_passive() is not None:
            raise SolverError("a MuJoCo passive callback is already installed (it is "
                              "process-wide): close the other ContactForce first")
        mujoco.set_mjcb_passive(self._passive)
        self._installed = True
        return self

    def __exit__(self, *exc) -> None:
        if self._installed:
            mujoco.set_mjcb_passive(None)
            self._installed = False


@dataclass(frozen=True)
class PrescribedMotion:
    """Trajectories imposed on MJCF joints: samples `positions` (n_samples × n_joints) [rad, m]
    at `time` [s] of `joints`, interpolated by C² cubic splines (velocities, accelerations)."""

    time: np.ndarray
    positions: np.ndarray
    joints: tuple[str, ...]

    def __post_init__(self):
        time = np.array(self.time, dtype=float)
        positions = np.array(self.positions, dtype=float)
        joints = tuple(self.joints)
        if time.ndim != 1 or time.size < 2 or np.any(np.diff(time) <= 0):
            raise InvalidParameterError("PrescribedMotion.time must be at least 2 increasing "
                                        f"samples [s], got {time!r}")
        if positions.shape != (time.size, len(joints)):
            raise InvalidParameterError(f"PrescribedMotion.positions has shape {positions.shape};"
                                        f" need {(time.size, len(joints))} (samples × joints)")
        if not np.all(np.isfinite(positions)):
            raise InvalidParameterError("PrescribedMotion.positions has non-finite values")
        translations = [j for j in joints if j in GH_TRANSLATIONS]
        if translations or len(set(joints)) != len(joints):
            raise InvalidParameterError(
                f"PrescribedMotion.joints {joints}: each joint once, and not the GH "
                f"translations {', '.join(GH_TRANSLATIONS)} (they are free in forward dynamics)")
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "joints", joints)

    @classmethod
    def hold(cls, joints: Sequence[str], values: Sequence[float], duration: float
             ) -> PrescribedMotion:
        """A constant posture `values` [rad] of `joints` over [0, duration] s."""
        return cls(np.array([0.0, duration]), np.array([values, values], dtype=float), joints)

    @classmethod
    def from_motion(cls, motion: Motion, joints: Sequence[str] = COORDINATES
                    ) -> PrescribedMotion:
        """The `joints` coordinates of a `shoulder_mj.kinematics.motion.Motion` (e.g. a preset; the
        girdle and forearm alone when a controller drives the GH rotations)."""
        unknown = [j for j in joints if j not in COORDINATES]
        if unknown:
            raise InvalidParameterError(f"unknown coordinates {', '.join(unknown)}; known: "
                                        + ", ".join(COORDINATES))
        return cls(motion.time, motion.q[:, [COORDINATES.index(j) for j in joints]], joints)

    @classmethod
    def from_storage(cls, storage: Storage, joints: Sequence[str]) -> PrescribedMotion:
        """The `joints` columns of a motion storage (degrees converted to radians)."""
        columns = np.column_stack([storage.column(j) for j in joints])
        return cls(storage.time, np.radians(columns) if storage.in_degrees else columns, joints)

    @cached_property
    def _pieces(self) -> np.ndarray:
        """The C² cubic spline's coefficients (4, n_samples - 1, n_joints), highest power first
        (scipy's PPoly layout), evaluated directly by `spline_sample`: a step samples it 6
        times, and CubicSpline.__call__ costs ~10 µs a call."""
        return np.ascontiguousarray(CubicSpline(self.time, self.positions, axis=0).c)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q_d, q̇_d, q̈_d at time t [s] (within the sampled span; the end pieces extend it)."""
        return spline_sample(self._pieces, self.time, t)

    def feedback_acceleration(self, t: float, position: np.ndarray, velocity: np.ndarray,
                              rate: float, timestep: float) -> np.ndarray:
        """q̈ = q̈_d + 2λ(q̇_d - q̇) + λ²(q_d - q) at time t [s], λ = rate [1/s] (the form of
        Eq 3.12, critically damped). Semi-implicit Euler's velocity after a step is the mean
        over it, (q_k - q_k-1)/h = q̇(t_k - h/2) + O(h²), so q̇_d is taken half a `timestep`
        back: comparing with q̇_d(t_k) would make the feedback fight an O(h) offset."""
        return spline_feedback(self._pieces, self.time, t, position, velocity, rate, timestep)


@njit(cache=True, error_model="numpy")
def spline_sample(pieces: np.ndarray, breaks: np.ndarray, t: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Value, first and second derivative at t of the piecewise cubic with coefficients
    `pieces` (4, n_breaks - 1, n), highest power first, on `breaks` (the end pieces extend
    beyond them)."""
    low, high = 0, breaks.size  # the piece: last break ≤ t, within [0, n_breaks - 2]
    while low < high:
        middle = (low + high) // 2
        if t < breaks[middle]:
            high = middle
        else:
            low = middle + 1
    piece = min(max(low - 1, 0), breaks.size - 2)
    x = t - breaks[piece]
    n = pieces.shape[2]
    q, rate, acceleration = np.empty(n), np.empty(n), np.empty(n)
    for j in range(n):
        c0, c1, c2, c3 = pieces[0, piece, j], pieces[1, piece, j], pieces[2, piece, j], \
            pieces[3, piece, j]
        q[j] = x * x * x * c0 + x * x * c1 + x * c2 + c3
        rate[j] = 3.0 * x * x * c0 + 2.0 * x * c1 + c2
        acceleration[j] = 6.0 * x * c0 + 2.0 * c1
    return q, rate, acceleration


@njit(cache=True, error_model="numpy")
def spline_feedback(pieces: np.ndarray, breaks: np.ndarray, t: float, position: np.ndarray,
                    velocity: np.ndarray, rate: float, timestep: float) -> np.ndarray:
    """`PrescribedMotion.feedback_acceleration` on the spline `pieces` (`spline_sample`)."""
    desired, _, acceleration = spline_sample(pieces, breaks, t)
    desired_velocity = spline_sample(pieces, breaks, t - 0.5 * timestep)[1]
    return acceleration + 2.0 * rate * (desired_velocity - velocity) \
        + rate**2 * (desired - position)


@njit(cache=True, error_model="numpy")
def computed_torque(inverse_rows: np.ndarray, dofs: np.ndarray, qpos: np.ndarray,
                    qvel: np.ndarray, qpos_index: np.ndarray, acceleration: np.ndarray,
                    pieces: np.ndarray, breaks: np.ndarray, t: float, rate: float,
                    timestep: float) -> np.ndarray:
    """The generalized force on `dofs` (their positions at `qpos_index`) that changes their
    acceleration from `acceleration` (all dofs) to the spline's feedback acceleration
    (`spline_feedback`): ((M⁻¹)_pp)⁻¹ (target - q̈_p), with inverse_rows = the rows `dofs` of
    M⁻¹."""
    target = spline_feedback(pieces, breaks, t, qpos[qpos_index], qvel[dofs], rate, timestep)
    mobility = np.empty((dofs.size, dofs.size))
    for i in range(dofs.size):
        for j in range(dofs.size):
            mobility[i, j] = inverse_rows[i, dofs[j]]
    change = np.empty(dofs.size)
    for i in range(dofs.size):
        change[i] = target[i] - acceleration[dofs[i]]
    return np.linalg.solve(mobility, change)


class Controller(Protocol):
    """Muscle string tensions per step: the plug for the tracking controller of Eq 3.10–3.13."""

    def tensions(self, time: float, mj_model: mujoco.MjModel, data: mujoco.MjData
                 ) -> np.ndarray:
        """Actuator commands (n_actuators,): string tensions [N], 0 ≤ f ≤ F_max. Called once
        per step at the current state with everything mj_forward computes up to date
        (kinematics, M, bias, passive and contact forces, qacc with the previous tensions and
        without the prescribed joints' torques, which are computed after the tensions).

        A controller may also have `advance(simulation, steps) -> (done, started)`: up to
        `steps` whole steps of the simulation in compiled code, the steps done and whether the
        next one has started (its forward done, its tensions held for its drive);
        `ForwardSimulation.run` uses it between recorded samples (`tracking.MuscleTracking`)."""


@dataclass(frozen=True)
class ForwardResult:
    """Recorded samples of a forward simulation. Positions/velocities per MJCF joint [rad, m];
    GH translation (= gh_tx, gh_ty, gh_tz) and contact vectors in the glenoid frame; contact
    force [N] and moment [N m] (about the head centre) act on the humerus (cartilage and
    labrum; capsule_force [N]: the capsule strings', also on the humerus); energies [J]:
    mechanical = kinetic + gravitational + elastic energy stored in the cartilage and the
    capsule; dissipation
    [W] by the cartilage damping; tracking_error = q_d - q of the prescribed joints [rad];
    tensions: actuator commands applied from each sample on (string tensions [N], actuator
    order); joint_reaction [N]: force the scapula exerts on the humerus through the joints
    (world frame), from mj_rnePostConstraint with the forces of the step. Without a contact
    model the contact fields are zero (NaN centre of pressure) and gh_translation is zero."""

    time: np.ndarray
    joint_names: tuple[str, ...]
    positions: np.ndarray
    velocities: np.ndarray
    gh_translation: np.ndarray
    contact_force: np.ndarray
    contact_moment: np.ndarray
    contact_area: np.ndarray
    max_pressure: np.ndarray
    center_of_pressure: np.ndarray
    max_strain: np.ndarray
    elastic_energy: np.ndarray
    mechanical_energy: np.ndarray
    dissipation: np.ndarray
    prescribed_joints: tuple[str, ...]
    tracking_error: np.ndarray
    tensions: np.ndarray
    joint_reaction: np.ndarray
    capsule_force: np.ndarray

    def joint(self, name: str) -> np.ndarray:
        """Position samples of one joint [rad or m]."""
        if name not in self.joint_names:
            raise InvalidParameterError(f"unknown joint '{name}'; known: "
                                        + ", ".join(self.joint_names))
        return self.positions[:, self.joint_names.index(name)]


class ForwardSimulation:
    """Six-DOF GH forward dynamics: contact, prescribed joints and an optional controller.

    contact: the cartilage model of the six-DOF export, or None for a model without GH
    translations (the 3-DOF export: an ideal ball joint). tracking_rate λ [1/s]: the critically
    damped feedback on the prescribed joints (keep λ · timestep ≲ 0.5). The model's own options
    (timestep, integrator, gravity, flags) are used; the contact is evaluated once per step
    with Euler and implicitfast (`mj_step1`/`mj_step2`) and at every stage with RK4. `data` is
    public: set external loads there (e.g. xfrc_applied) between `reset` and `run`.
    """

    def __init__(self, mj_model: mujoco.MjModel, contact: HumeralHeadContact | None,
                 motion: PrescribedMotion | None = None, controller: Controller | None = None,
                 tracking_rate: float = 100.0):
        if not tracking_rate > 0:
            raise InvalidParameterError(f"tracking_rate must be positive [1/s], got "
                                        f"{tracking_rate!r}")
        self.mj_model = package_dynamics(mj_model)  # in place: the package's own dynamics
        self.data = mujoco.MjData(mj_model)
        self.contact_force = None if contact is None else ContactForce(mj_model, contact)
        self.motion = motion
        self.controller = controller
        self.tracking_rate = tracking_rate
        self._rk4 = mj_model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        if motion is not None and self._rk4:
            raise InvalidParameterError(
                "prescribed motion needs the Euler, implicit or implicitfast integrator: RK4 "
                "would hold the computed torque over its four stages (unstable near the GH "
                "Z-Y-Z singularity); RK4 suits models without prescribed joints")
        joints = () if motion is None else motion.joints
        ids = [_joint_id(mj_model, j, "prescribed motion") for j in joints]
        self.prescribed_qpos = mj_model.jnt_qposadr[ids].astype(int)
        self.prescribed_dof = mj_model.jnt_dofadr[ids].astype(int)
        self.joint_names = tuple(mj_model.joint(i).name for i in range(mj_model.njnt))
        self.humerus = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, "humerus")
        if self.humerus < 0:
            raise InvalidParameterError("the MuJoCo model has no body 'humerus': not an export "
                                        "of the shoulder model")
        self._unit_rows = np.eye(mj_model.nv)[self.prescribed_dof]
        self._inverse_rows = np.empty_like(self._unit_rows)
        self._bind()

    def _bind(self) -> None:
        """The C pointers and the views of `data`'s arrays that the step's compiled calls take,
        made once per MjData (again by `run` if `data` was replaced)."""
        d = self.data
        self._pointers = mujoco_c.addresses(self.mj_model, d)
        self._contact_arguments = None if self.contact_force is None \
            else self.contact_force.arguments(d)
        self._ctrl, self._applied = d.ctrl, d.qfrc_applied
        self._torque_arguments = (self._inverse_rows, self._unit_rows, self.prescribed_dof,
                                  d.qpos, d.qvel, self.prescribed_qpos, d.qacc, d.qfrc_applied)

    def reset(self, translation: Sequence[float] = (0.0, 0.0, 0.0),
              translation_velocity: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        """State at the motion's start: prescribed joints on their trajectory, the GH head
        centre at `translation` [m] moving at `translation_velocity` [m/s] (glenoid frame; zero
        without a contact model), every other joint at 0 and at rest."""
        mujoco.mj_resetData(self.mj_model, self.data)
        if self.contact_force is not None:
            self.data.qpos[self.contact_force.slide_qpos] = translation
            self.data.qvel[self.contact_force.slide_dof] = translation_velocity
        elif np.any(translation) or np.any(translation_velocity):
            raise InvalidParameterError("a GH translation needs the six-DOF model and a "
                                        "contact model; this simulation has none")
        if self.motion is not None:
            self.data.time = self.motion.time[0]
            self.data.qpos[self.prescribed_qpos] = self.motion.sample(self.data.time)[0]
            self.data.qvel[self.prescribed_dof] = self.motion.sample(
                self.data.time - 0.5 * self.mj_model.opt.timestep)[1]

    def run(self, duration: float, record_every: int = 1,
            progress: Callable[[int, int], None] | None = None) -> ForwardResult:
        """Integrate from the current state for `duration` [s], recording every
        `record_every` steps (and the first and last states); `progress(step, steps)` is
        called every 2 % of the steps. A SolverError raised by the controller gets the
        samples recorded so far as `partial` (a ForwardResult)."""
        m, d = self.mj_model, self.data
        steps = round(duration / m.opt.timestep)
        if steps < 1 or not (isinstance(record_every, int) and record_every >= 1):
            raise InvalidParameterError(f"need duration ≥ one timestep ({m.opt.timestep} s) and "
                                        f"an integer record_every ≥ 1; got {duration}, "
                                        f"{record_every!r}")
        end = d.time + steps * m.opt.timestep
        if self.motion is not None and not (self.motion.time[0] <= d.time
                                            and end <= self.motion.time[-1] + 1e-12):
            raise InvalidParameterError(
                f"simulation span [{d.time:.6g}, {end:.6g}] s is outside the prescribed motion's "
                f"[{self.motion.time[0]:.6g}, {self.motion.time[-1]:.6g}] s")
        if self._pointers[1] != d._address:
            self._bind()
        rows: list[tuple] = []
        report = max(1, steps // 50)
        collecting = gc.isenabled()
        gc.disable()  # the loop makes no reference cycles: no collector passes over the rows
        try:
            # RK4 evaluates the contact at every stage, inside mj_forward: as a passive callback
            with self.contact_force if self._rk4 and self.contact_force else nullcontext():
                step = 0
                while step <= steps:
                    marks = [steps, step + record_every - step % record_every]
                    if progress is not None:
                        marks.append(step + report - step % report)
                    started = False  # the step's forward done by `_advance`
                    if step % record_every and (progress is None or step % report):
                        done, started = self._advance(min(marks) - step)
                        step += done
                        if done and not started:
                            continue
                    if not started:
                        self._forward()
                    self._drive()
                    if step % record_every == 0 or step == steps:
                        rows.append(self._record())
                    if step < steps:
                        self._step()
                    if progress is not None and (step % report == 0 or step == steps):
                        progress(step, steps)
                    step += 1
        except SolverError as exc:
            exc.partial = self._result(rows) if rows else None
            raise
        finally:
            if collecting:
                gc.enable()
        return self._result(rows)

    def _advance(self, steps: int) -> tuple[int, bool]:
        """Up to `steps` whole steps (forward, drive, step) by the controller's compiled
        `advance` where it has one (not with RK4 or without prescribed motion): the steps
        done and whether the next one has started (its forward done, its tensions held for
        its drive). Otherwise none, and the next one not started."""
        advance = getattr(self.controller, "advance", None)
        if advance is None or self._rk4 or self.motion is None:
            return 0, False
        return advance(self, steps)

    def start_arguments(self) -> tuple:
        """`step_start`'s arguments after the C pointers."""
        return self._applied, self.prescribed_dof, self._contact_arguments

    def torque_arguments(self) -> tuple:
        """ctrl, then `prescribed_torque`'s arguments after `recompute` but for the time and
        step: for a compiled controller's steps (`tracking.tracked_steps`)."""
        return (self._ctrl, *self._torque_arguments, self.motion._pieces, self.motion.time,
                self.tracking_rate)

    def _forward(self) -> None:
        """Everything mj_forward computes at the current state, with zero torque on the
        prescribed joints; Euler and implicitfast stop before integrating (`mj_step1`, whose
        last force stage is the passive one) and add the contact wrench to qfrc_passive there,
        once per step, as the passive callback would."""
        if self._rk4:
            self.data.qfrc_applied[self.prescribed_dof] = 0.0
            mujoco.mj_forward(self.mj_model, self.data)
            return
        finite = step_start(*self._pointers, self._applied, self.prescribed_dof,
                            self._contact_arguments)
        if self.contact_force is not None:
            self.contact_force.check(finite, self.data)

    def _accelerate(self) -> None:
        accelerate(*self._pointers)

    def _step(self) -> None:
        if self._rk4:
            mujoco.mj_step(self.mj_model, self.data)
        else:
            mujoco.mj_step2(self.mj_model, self.data)

    def _drive(self) -> None:
        """Controller tensions, then the computed torque of the prescribed joints (the
        acceleration is recomputed in between). mj_step2 recomputes the step's acceleration
        from these forces; `_record` does it for the record."""
        m, d = self.mj_model, self.data
        time = d.time
        if self.controller is not None:
            tensions = np.asarray(self.controller.tensions(time, m, d), dtype=float)
            if tensions.shape != (m.nu,) or not math.isfinite(tensions.sum()):
                raise InvalidParameterError(
                    f"controller at t = {time:.6g} s: need {m.nu} finite tensions [N] (one "
                    f"per actuator), got shape {tensions.shape}")
            self._ctrl[:] = tensions
        if self.motion is None:
            return
        motion = self.motion
        prescribed_torque(*self._pointers, self.controller is not None,  # SPEC §6, Eq 3.12
                          *self._torque_arguments, motion._pieces, motion.time, time,
                          self.tracking_rate, m.opt.timestep)

    def _record(self) -> tuple:
        m, d = self.mj_model, self.data
        contact = NO_CONTACT if self.contact_force is None else self.contact_force.last
        self._accelerate()  # the step's acceleration, as mj_step2 (or mj_step) computes it
        mujoco.mj_rnePostConstraint(m, d)  # with the step's forces and acceleration
        mujoco.mj_energyPos(m, d)
        mujoco.mj_energyVel(m, d)
        error = np.zeros(0)
        if self.motion is not None:
            error = self.motion.sample(d.time)[0] - d.qpos[self.prescribed_qpos]
        return (d.time, d.qpos.copy(), d.qvel.copy(), contact,
                d.energy[0] + d.energy[1] + contact.stored_energy, error, d.ctrl.copy(),
                d.cfrc_int[self.humerus, 3:].copy())

    def _result(self, rows: list[tuple]) -> ForwardResult:
        time, qpos, qvel, contacts, energy, error, tensions, reaction = zip(*rows)
        qpos, qvel = np.array(qpos), np.array(qvel)
        joints = [self.mj_model.joint(n) for n in self.joint_names]
        translation = np.zeros((len(rows), 3)) if self.contact_force is None \
            else qpos[:, self.contact_force.slide_qpos]

        def field(name: str) -> np.ndarray:
            return np.array([getattr(c, name) for c in contacts])

        return ForwardResult(
            time=np.array(time), joint_names=self.joint_names,
            positions=qpos[:, [j.qposadr[0] for j in joints]],
            velocities=qvel[:, [j.dofadr[0] for j in joints]],
            gh_translation=translation, contact_force=field("force"),
            contact_moment=field("moment"), contact_area=field("area"),
            max_pressure=field("max_pressure"), center_of_pressure=field("center_of_pressure"),
            max_strain=field("max_strain"), elastic_energy=field("elastic_energy"),
            mechanical_energy=np.array(energy), dissipation=field("dissipation"),
            prescribed_joints=() if self.motion is None else self.motion.joints,
            tracking_error=np.array(error), tensions=np.array(tensions),
            joint_reaction=np.array(reaction),
            capsule_force=np.array([c.capsule.force for c in contacts]))
