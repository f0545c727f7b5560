"""Muscle-driven tracking of the glenohumeral rotations (SPEC §6, thesis Eq 3.10–3.13).

The GH coordinates split into the rotations q_r (GH_ROTATIONS) and the translations q_t
(gh_tx, gh_ty, gh_tz). Muscles make q_r follow the motion; q_t is not controlled: it follows
from the muscle, gravity, inertial and contact forces. Every step the string tensions f solve

    min ½ fᵀ E f,  E = diag(1 / PCSA_k²)       (the sum of squared stresses, Eq 3.13)
    s.t. M11 v + L_r(q, q̇) = W_g f              (the rotation rows of M q̈ + ... = τ)
         N Rᵀ (U f - F_arm) ≥ 0                   (the joint load in the fossa cone, below)
         f_min ≤ f ≤ f_max = K · PCSA

with v = q̈_rd - 2λ(q̇_r - q̇_rd) - λ²(q_r - q_rd) (Eq 3.12). From MuJoCo's quantities at the
current state: M11 = M_rr - A (mj_fullM's rotation block without the hinge armature A),
W_g = -∂L/∂q_r of the controlled strings (ten_J), and L_r = M_rp a_p - F_r with a_p the
prescribed joints' accelerations (`PrescribedMotion.feedback_acceleration`, as the simulation
drives them) and F_r everything else on the rotation rows: -qfrc_bias (gravity, Coriolis),
qfrc_passive (the contact wrench), applied and constraint forces. The translation accelerations
enter as zero (the head held, as Eq 3.9 writes L_r(q, q̇) without them): M_rt q̈_t is left to the
feedback. Solving for the exact q̈_r = v with q̈_t eliminated instead makes the muscles cancel
the arm's pivoting about its centre of mass whenever the contact pushes the head, with about ten
times the contact force change, which threw the head out of the fossa within 15 ms.

The Z-Y-Z singularity. At the hanging arm (gh_elevation = 0) plane of elevation and axial
rotation turn about one axis: their rows of W_g coincide and muscles cannot move the coordinates
apart. The exporter's armature A (1e-6 kg m² per GH hinge) keeps M invertible there; it is
driven by its own hinge torque A v (qfrc_applied, ≤ 1e-5 N m), not by the muscles, so the
equality stays consistent, and `_proxsuite` orthonormalises its rows so that ProxSuite does not
crawl on the nearly equal ones. The tracking error is also reported as the humerus orientation
error (`gh_orientation_error`), which the coordinates' undefined split near the singularity
does not inflate.

Stability cone (a departure from Eq 3.13). The thesis's cartilage covers its whole glenoid
sphere, so a hanging arm rests on it; this package's layer covers the fossa only, and a joint
load tilted beyond what the fossa holds (about 25° at 35 N, 16° inferior–superior and 7°
posterior–anterior at 660 N) pushes the head over the rim. So the tensions also keep the
predicted joint load c = U f - F_arm (muscles plus gravity and inertia on the arm, the force
the humerus presses into the glenoid with the head held) inside the SPEC §2 stability cone
(`joint_reaction.StabilityCone`, apex GH) narrowed to `stability_margin` of the fossa radii:
the rotator-cuff compression the CNS supplies. U are the strings' net forces on the arm per
newton: with the six-DOF export -∂L/∂q_t along the slide axes (the slides translate the whole
arm), otherwise from the path points (`joint_reaction.ArmStringForces`, 20 times slower; the
two agree, tests/test_tracking.py). F_arm is the net force the arm needs
(`mj_rnePostConstraint` with q̈ = (v, a_p, 0) and no actuator force).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
import proxsuite
from numba import njit
from scipy.optimize import linprog
from scipy.spatial.transform import Rotation

from shoulder_mj.forward import mujoco_c
from shoulder_mj.forward.contact import HumeralHeadContact
from shoulder_mj.errors import InvalidParameterError, SolverError
from shoulder_mj.forward.forward_dynamics import (GH_TRANSLATIONS, ForwardSimulation,
                                                  PrescribedMotion, prescribed_torque,
                                                  spline_feedback, step_start)
from shoulder_mj.forward.tension_qp import FREE, solve_tension_qp
from shoulder_mj.dynamics.joint_reaction import ArmStringForces, StabilityCone
from shoulder_mj.kinematics.motion import Motion
from shoulder_mj.model.definition import ShoulderModel
from shoulder_mj.names import COORDINATES, MUSCLE_GROUPS

GH_ROTATIONS: tuple[str, ...] = ("gh_plane_of_elevation", "gh_elevation", "gh_axial_rotation")
"""The tracked coordinates q_r (SPEC §6)."""

PRESCRIBED: tuple[str, ...] = tuple(c for c in COORDINATES if c not in GH_ROTATIONS)
"""Girdle and forearm: prescribed from the motion (computed torque), not muscle-driven."""

GH_MUSCLES: tuple[str, ...] = (
    "deltoid_clavicular", "deltoid_acromial", "deltoid_scapular",
    "supraspinatus", "infraspinatus", "subscapularis", "teres_minor",
    "teres_major", "coracobrachialis", "latissimus_dorsi_lumbar", "pectoralis_major_sternal",
)  # fmt: skip
"""The thesis's "11 major muscles spanning the GH joint" (ch. 3): the deltoid's three parts,
the rotator cuff, teres major, coracobrachialis and, for latissimus dorsi and pectoralis major,
their part of largest PCSA. The biarticular biceps and triceps heads are left out: their elbow
torques would act on a prescribed joint."""

TRACKING_RATE = 4.0
"""λ [1/s] of Eq 3.12 (time constant 0.25 s). The feedforward is exact up to the omitted head
acceleration, so the feedback only corrects slow drift; a faster one couples the muscles' shear
on the head to its barely damped sliding mode in the fossa (25–50 Hz). Measured on the 7.2 s
abduction (benchmarks/README_simulate.md): λ = 2–6 run through with a largest orientation error
of 1.3–1.7e-3 rad, 8 fails at 5.5 s, 10 at 4.3 s, 15 at 2.2 s; 4 is half the failing rate."""

STABILITY_MARGIN = 0.15
"""Fraction of the fossa radii within which the predicted joint load's line must meet the
glenoid plane (module docstring). Measured on the 7.2 s abduction: the cone binds at every step;
0.1–0.25 run through, with head translation ranges growing with the margin (inferior–superior
0.47 to 1.17 mm), 0.3 loses the head at 6.5 s; 0.15 keeps a margin on both sides."""


QP_SOLVERS = ("active-set", "proxsuite")
"""The tension QP's solvers: the exact compiled active-set method without the cone
(`tension_qp`; ProxSuite with the cone and where it does not converge) and ProxSuite alone (the
reference, to its eps_abs `tolerance`)."""

_CONE_FACETS = 16
_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
_WARM_START = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT


@dataclass(frozen=True)
class QPStatistics:
    """Solver bookkeeping over a run: solves, total and largest ProxSuite iterations of one
    solve, solves repeated from a cold start after a warm start failed, and the largest
    equality residual [N m]."""

    solves: int
    iterations: int
    max_iterations: int
    cold_restarts: int
    max_residual: float


class MuscleTracking:
    """The tracking controller (a `forward.Controller`) of Eq 3.10–3.13 for an exported MJCF
    model (3-DOF or six-DOF GH): string tensions of `muscles` [group names] that make the GH
    rotations follow `motion`; every other actuator gets zero.

    tracking_rate λ [1/s] (Eq 3.12); prescribed_rate [1/s]: the girdle and forearm feedback
    (as `ForwardSimulation.tracking_rate`); stability_margin (module docstring; None: Eq 3.13
    without the cone); min_activation: f_min as a fraction of f_max; tolerance [N]: ProxSuite's
    eps_abs on the orthonormalised equality rows (`_proxsuite`) and the cone rows; control_period
    [s]: the QP is solved every control_period (a whole number of time steps; None: every step)
    and its tensions held in between (`choices.CONTROL_PERIOD`). Build the
    simulation with `simulation` and its initial state with `start`, so that the prescribed
    joints and the controller share one motion and rate. The controller sets the GH hinges'
    qfrc_applied (their armature torque, module docstring).
    """

    def __init__(self, mj_model: mujoco.MjModel, model: ShoulderModel, motion: Motion,
                 muscles: Sequence[str] = GH_MUSCLES, tracking_rate: float = TRACKING_RATE,
                 prescribed_rate: float = 100.0, stability_margin: float | None = None,
                 min_activation: float = 0.0, tolerance: float = 1e-6,
                 control_period: float | None = None, qp_solver: str = "active-set"):
        if qp_solver not in QP_SOLVERS:
            raise InvalidParameterError(f"unknown qp_solver {qp_solver!r}; choose one of "
                                        + ", ".join(QP_SOLVERS))
        self.qp_solver = qp_solver
        self.muscles = _checked_muscles(muscles, mj_model)
        for name, value in (("tracking_rate", tracking_rate), ("prescribed_rate",
                                                                prescribed_rate),
                            ("tolerance", tolerance)):
            if not (np.isfinite(value) and value > 0):
                raise InvalidParameterError(f"{name} must be positive, got {value!r}")
        if not 0.0 <= min_activation < 1.0:
            raise InvalidParameterError(f"min_activation must be in [0, 1) (a fraction of "
                                        f"f_max), got {min_activation!r}")
        step = mj_model.opt.timestep
        control_period = step if control_period is None else control_period
        if not (np.isfinite(control_period) and control_period >= step * (1 - 1e-9)
                and abs(control_period / step - round(control_period / step)) < 1e-9):
            raise InvalidParameterError(f"control_period must be a whole number of time steps "
                                        f"({step} s), got {control_period!r}")
        if stability_margin is not None and not 0.0 < stability_margin <= 1.0:
            raise InvalidParameterError(f"stability_margin must be in (0, 1] (a fraction of "
                                        f"the fossa radii) or None, got {stability_margin!r}")
        self.mj_model, self.model = mj_model, model
        self.tracking_rate, self.prescribed_rate = tracking_rate, prescribed_rate
        self.stability_margin, self.tolerance = stability_margin, tolerance
        self.control_period = control_period
        self.desired = PrescribedMotion.from_motion(motion, GH_ROTATIONS)
        self.prescribed = PrescribedMotion.from_motion(motion, PRESCRIBED)

        def dofs(names):
            ids = [mj_model.joint(n).id for n in names]
            return mj_model.jnt_qposadr[ids], mj_model.jnt_dofadr[ids]

        self._rotation_qpos, self._rotation_dof = dofs(GH_ROTATIONS)
        self._prescribed_qpos, self._prescribed_dof = dofs(PRESCRIBED)
        self.actuators = np.array([i for i in range(mj_model.nu)
                                   if _group(mj_model.actuator(i).name) in self.muscles])
        self.string_names = tuple(mj_model.actuator(i).name for i in self.actuators)
        self._tendons = mj_model.actuator_trnid[self.actuators, 0]
        self._armature = mj_model.dof_armature[self._rotation_dof].copy()
        counts = {g: sum(_group(s) == g for s in self.string_names) for g in self.muscles}
        pcsa = np.array([model.muscles[_group(s)].pcsa_cm2 / counts[_group(s)]
                         for s in self.string_names])  # SPEC §2: group PCSA / strings
        self.max_tension = model.specific_tension * pcsa  # f_max = K · PCSA [N]
        self.min_tension = min_activation * self.max_tension
        self._stress_weight = 1.0 / pcsa**2  # E [cm⁻⁴]: fᵀ E f = Σ (f / PCSA)² [(N/cm²)²]
        slides = [mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, n)
                  for n in GH_TRANSLATIONS]
        self._slides = None if min(slides) < 0 else np.array(slides)
        self._arm_forces = ArmStringForces(mj_model) if self._slides is None else None
        self._humerus = mj_model.body("humerus").id
        self._scapula = mj_model.body("scapula").id
        rest = mujoco.MjData(mj_model)
        mujoco.mj_kinematics(mj_model, rest)  # qpos0: the reference posture
        self.glenoid_axes = rest.xmat[self._scapula].reshape(3, 3).T @ model.glenoid.axes
        self._cone = None if stability_margin is None else _narrowed_cone(model,
                                                                           stability_margin)
        self._mass = np.zeros((mj_model.nv, mj_model.nv))
        self._qp: proxsuite.proxqp.dense.QP | None = None
        self._bounds_state = np.full(len(self.actuators), FREE)  # the active set, warm
        self._stats = np.zeros(5)  # QPStatistics' fields, kept by compiled code too
        self._commands = np.zeros(mj_model.nu)  # the compiled solve's outputs
        self._rows = (np.zeros((len(GH_ROTATIONS), len(self.actuators))),
                      np.zeros(len(GH_ROTATIONS)), np.zeros(len(GH_ROTATIONS)),
                      np.zeros(len(PRESCRIBED)))  # W_g, right-hand side, v, a_p
        self._bound: tuple = (None, None)  # (data, `tracked_commands`' arguments for it)
        # (time of the last update, hold): the commands are held while t < the sum
        self._clock = np.array([-np.inf, control_period - 0.5 * step])

    @property
    def statistics(self) -> QPStatistics:
        solves, iterations, largest, restarts, residual = self._stats
        return QPStatistics(int(solves), int(iterations), int(largest), int(restarts),
                            float(residual))

    def simulation(self, contact: HumeralHeadContact | None) -> ForwardSimulation:
        """A ForwardSimulation of this controller's model: the girdle and forearm prescribed
        from the motion, the GH rotations driven by this controller; contact: the cartilage of
        the six-DOF export, None for the 3-DOF one."""
        return ForwardSimulation(self.mj_model, contact, self.prescribed, self,
                                 self.prescribed_rate)

    def start(self, simulation: ForwardSimulation) -> None:
        """The motion's initial state: everything on the motion at its first instant and, with
        a contact model, the head seated where the cartilage carries the predicted joint load
        (`seat_head`) at rest relative to the glenoid."""
        simulation.reset()
        self._clock[0] = -np.inf  # the first step solves afresh, from no active set
        self._bounds_state[:] = FREE
        m, d = self.mj_model, simulation.data
        t0 = float(self.desired.time[0])
        d.qpos[self._rotation_qpos] = self.desired.sample(t0)[0]
        d.qvel[self._rotation_dof] = self.desired.sample(t0 - 0.5 * m.opt.timestep)[1]
        if simulation.contact_force is None:
            return
        translation = np.zeros(3)
        for _ in range(2):  # the string paths move with the head: settle once more
            d.qpos[simulation.contact_force.slide_qpos] = translation
            mujoco.mj_forward(m, d)
            tensions = self._solved_commands(t0, m, d)[self.actuators]
            translation = seat_head(simulation.contact_force.contact, self.glenoid_in(d).T
                                    @ self.predicted_joint_load(t0, d, tensions))
        d.qpos[simulation.contact_force.slide_qpos] = translation

    def glenoid_in(self, data: mujoco.MjData) -> np.ndarray:
        """Glenoid frame axes (columns) in the world frame at the current state."""
        return data.xmat[self._scapula].reshape(3, 3) @ self.glenoid_axes

    def tensions(self, time: float, mj_model: mujoco.MjModel, data: mujoco.MjData
                 ) -> np.ndarray:
        """Actuator commands: the QP's string tensions [N] on `muscles`, zero elsewhere; solved
        every `control_period` and held in between (zero-order hold, with the hinges' rotor
        torques)."""
        if time >= self._clock[0] + self._clock[1]:
            self._solved_commands(time, mj_model, data)
            self._clock[0] = time
        return self._commands

    def advance(self, simulation: ForwardSimulation, steps: int) -> tuple[int, bool]:
        """Up to `steps` whole steps of `simulation` (its `_forward`, `_drive` with these
        tensions, `_step`) in one compiled call (`tracked_steps`); returns the steps done and
        whether the next one has started: its tensions needed ProxSuite (the active set did
        not converge, or qp_solver "proxsuite"), solved here and held for its drive (with
        the cone nothing is done)."""
        if self._cone is not None:
            return 0, False
        data, m = simulation.data, self.mj_model
        done, status = tracked_steps(
            *mujoco_c.addresses(m, data), steps, data.time, m.opt.timestep,
            simulation.start_arguments(), self._arguments(data), self._clock,
            self.qp_solver == "active-set", simulation.torque_arguments())
        if status == NOT_FINITE:
            simulation.contact_force.check(False, data)
        if status == UNSOLVED:
            self._fallback(data.time, data)
            self._clock[0] = data.time
        return done, status == UNSOLVED

    def _solved_commands(self, time: float, mj_model: mujoco.MjModel, data: mujoco.MjData
                         ) -> np.ndarray:
        """The tension QP solved at the current state: actuator commands, and the hinges' rotor
        torques set in data.qfrc_applied: the problem, the rotors and, without the cone, the
        active-set solver in one compiled call (`tracked_commands`); ProxSuite with the cone,
        where the active set does not converge, or with qp_solver "proxsuite"."""
        active_set = self.qp_solver == "active-set" and self._cone is None
        if not tracked_commands(*mujoco_c.addresses(mj_model, data), *self._arguments(data),
                                time, mj_model.opt.timestep, active_set):
            self._fallback(time, data)
        return self._commands

    def _fallback(self, time: float, data: mujoco.MjData) -> None:
        """ProxSuite on the problem `tracked_commands` left in its buffers, with the cone rows
        at the current state, into the commands."""
        moment_arms, required, v, a_p = self._rows
        cone, cone_bound = self._cone_rows(data, self._arm_load(data, v, a_p),
                                           self.strings_on_arm(data))
        self._commands[:] = self._proxsuite_commands(time, moment_arms, required, cone,
                                                     cone_bound)

    def _arguments(self, data: mujoco.MjData) -> tuple:
        """`tracked_commands`' arguments after the C pointers, for `data` (views of its arrays,
        made once per data)."""
        if self._bound[0] is not data:
            m, desired, prescribed = self.mj_model, self.desired, self.prescribed
            self._bound = data, (
                self._mass, (data.ten_J, m.ten_J_rownnz, m.ten_J_rowadr, m.ten_J_colind),
                (data.qpos, data.qvel, data.qfrc_smooth, data.qfrc_actuator,
                 data.qfrc_constraint, data.qfrc_applied),
                (desired._pieces, desired.time, prescribed._pieces, prescribed.time,
                 self.tracking_rate, self.prescribed_rate, self._tendons, self._rotation_qpos,
                 self._rotation_dof, self._prescribed_qpos, self._prescribed_dof,
                 self._armature),
                (self._stress_weight, self.min_tension, self.max_tension, self.actuators,
                 self._bounds_state, self._stats), self._commands, self._rows)
        return self._bound[1]

    def predicted_joint_load(self, time: float, data: mujoco.MjData, tensions: np.ndarray
                             ) -> np.ndarray:
        """The joint reaction c = F_arm - Uᵀ f [N] (world) the QP predicts with string
        tensions f [N] (`string_names` order) at the current state: the load the cartilage
        must carry with the head held (module docstring)."""
        v, a_p = self._accelerations(time, data)
        return self._arm_load(data, v, a_p) - self.strings_on_arm(data).T @ tensions

    def _accelerations(self, time: float, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """v of Eq 3.12 (GH rotations) and the prescribed joints' feedback accelerations."""
        return self._problem(time, data)[:2]

    def _problem(self, time: float, data: mujoco.MjData) -> tuple[np.ndarray, ...]:
        """v, a_p (`_accelerations`), W_g and the right-hand side M11 v + M_rp a_p - F_r of
        M11 v + L_r = W_g f (module docstring) at the current state (`tension_problem`)."""
        m, d = self.mj_model, data
        mujoco.mj_fullM(m, d, self._mass)
        desired, prescribed = self.desired, self.prescribed
        return tension_problem(
            self._mass, d.ten_J, m.ten_J_rownnz, m.ten_J_rowadr, m.ten_J_colind, d.qpos, d.qvel,
            d.qfrc_smooth, d.qfrc_actuator, d.qfrc_constraint, d.qfrc_applied, time,
            m.opt.timestep, desired._pieces, desired.time, prescribed._pieces, prescribed.time,
            self.tracking_rate, self.prescribed_rate, self._tendons, self._rotation_qpos,
            self._rotation_dof, self._prescribed_qpos, self._prescribed_dof, self._armature)

    def strings_on_arm(self, data: mujoco.MjData) -> np.ndarray:
        """Net force [N] of each controlled string on the arm per newton of tension (n, 3),
        world frame, after MuJoCo's tendon stage at the current state (module docstring)."""
        if self._slides is None:
            return self._arm_forces(data).force[self.actuators]  # rows: actuators
        m = self.mj_model
        return slide_string_forces(data.ten_J, m.ten_J_rownnz, m.ten_J_rowadr, m.ten_J_colind,
                                   self._tendons, m.jnt_dofadr[self._slides],
                                   data.xaxis[self._slides])

    def _arm_load(self, d: mujoco.MjData, v: np.ndarray, a_p: np.ndarray) -> np.ndarray:
        """F_arm = m a_com - m g - F_external of the arm [N], world: mj_rnePostConstraint's
        cfrc_int of the humerus at q̈ = (v, a_p, 0) without actuator forces."""
        return arm_load(*mujoco_c.addresses(self.mj_model, d), d.qacc, d.actuator_force,
                        d.cfrc_int, self._rotation_dof, v, self._prescribed_dof, a_p,
                        self._humerus)

    def _cone_rows(self, d: mujoco.MjData, load: np.ndarray, strings: np.ndarray):
        """N Rᵀ (U f - F_arm) ≥ 0 as C f ≥ l (no rows without a cone)."""
        if self._cone is None:
            return None, None
        return cone_rows(self._cone.normals, d.xmat[self._scapula].reshape(3, 3),
                         self.glenoid_axes, strings, load)

    def _proxsuite_commands(self, time: float, moment_arms: np.ndarray, required: np.ndarray,
                            cone: np.ndarray | None, cone_bound: np.ndarray | None
                            ) -> np.ndarray:
        """The actuator commands of the tension QP solved by ProxSuite (`_proxsuite`)."""
        commands = np.zeros(self.mj_model.nu)
        commands[self.actuators] = self._proxsuite(time, moment_arms, required, cone,
                                                   cone_bound)
        return commands

    def _proxsuite(self, time: float, moment_arms: np.ndarray, required: np.ndarray,
                   cone: np.ndarray | None, cone_bound: np.ndarray | None) -> np.ndarray:
        """ProxSuite dense QP, warm-started from the previous step; the status is checked
        every step and a failed warm start repeated cold once before giving up. The equality
        rows enter orthonormalised (S⁻¹ Uᵀ of A = U S Vᵀ, an invertible row transform): near
        the Z-Y-Z singularity two rows of W_g become nearly equal, which ProxSuite then needs
        thousands of iterations for. Rank-deficient rows (fewer than 3 strings) stay as they
        are, for the feasibility diagnosis."""
        rows, rhs = orthonormal_rows(moment_arms, required)
        qp = self._qp
        if qp is None:
            qp = proxsuite.proxqp.dense.QP(len(self.actuators), len(required),
                                           0 if cone is None else len(cone_bound), True,
                                           proxsuite.proxqp.dense.HessianType.Diagonal)
            qp.settings.eps_abs = self.tolerance
            qp.settings.eps_rel = 0.0
            qp.settings.max_iter = 200  # warm solves take 2-25 over the 7.2 s abduction
            upper = None if cone is None else np.full(len(cone_bound), 1e20)
            qp.init(np.diag(self._stress_weight), np.zeros(len(self.actuators)), rows, rhs,
                    cone, cone_bound, upper, self.min_tension, self.max_tension)
            qp.solve()
            # only now: a warm start before any result crashes ProxSuite 0.8
            qp.settings.initial_guess = _WARM_START
            self._qp = qp
        else:
            qp.update(A=rows, b=rhs, C=cone, l=cone_bound)
            qp.solve()
        info = qp.results.info
        status, iterations = info.status, info.iter
        stats = self._stats
        stats[0] += 1
        stats[1] += iterations
        stats[2] = max(stats[2], iterations)
        if status != _SOLVED:
            stats[3] += 1
            qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.NO_INITIAL_GUESS
            qp.solve()
            qp.settings.initial_guess = _WARM_START
            status = qp.results.info.status
        if status != _SOLVED:
            raise SolverError(self._failure(time, status, required, rows, rhs, cone, cone_bound))
        tensions, residual = within_bounds(qp.results.x, self.min_tension, self.max_tension,
                                           moment_arms, required)  # eps_abs slack
        stats[4] = max(stats[4], residual)
        return tensions

    def _failure(self, time: float, status, required: np.ndarray, rows: np.ndarray,
                 rhs: np.ndarray, cone: np.ndarray | None, cone_bound: np.ndarray | None) -> str:
        """Why the QP failed: feasibility of its constraints by linear programming (HiGHS),
        without and with the stability cone."""
        torques = ", ".join(f"{n} {t:.3g}" for n, t in zip(GH_ROTATIONS, required))
        bounds = list(zip(self.min_tension, self.max_tension))
        zero = np.zeros(len(self.actuators))
        torques_only = linprog(zero, A_eq=rows, b_eq=rhs, bounds=bounds).status != 2
        with_cone = cone is None or linprog(zero, A_eq=rows, b_eq=rhs, A_ub=-cone,
                                            b_ub=-cone_bound, bounds=bounds).status != 2
        muscles = ", ".join(self.muscles)
        if not torques_only:
            reason = (f"infeasible: the strings of {muscles} cannot produce the GH torques "
                      f"[{torques}] N m within f_min ≤ f ≤ K·PCSA")
        elif not with_cone:
            reason = (f"infeasible: the strings of {muscles} produce the GH torques "
                      f"[{torques}] N m only with the joint load outside the stability cone "
                      f"(margin {self.stability_margin:g}): the head would leave the fossa")
        else:
            reason = (f"not solved ({status.name} after {self._qp.results.info.iter} "
                      f"iterations) although feasible; GH torques [{torques}] N m")
        return f"muscle tracking at t = {time:.4f} s: the tension QP is {reason}"


@njit(cache=True, error_model="numpy")
def tension_problem(mass: np.ndarray, tendon_jacobian: np.ndarray, rownnz: np.ndarray,
                    rowadr: np.ndarray, colind: np.ndarray, qpos: np.ndarray, qvel: np.ndarray,
                    smooth: np.ndarray, actuator: np.ndarray, constraint: np.ndarray,
                    applied: np.ndarray, time: float, timestep: float,
                    desired_pieces: np.ndarray, desired_breaks: np.ndarray,
                    prescribed_pieces: np.ndarray, prescribed_breaks: np.ndarray,
                    tracking_rate: float, prescribed_rate: float, tendons: np.ndarray,
                    rotation_qpos: np.ndarray, rotation: np.ndarray,
                    prescribed_qpos: np.ndarray, prescribed: np.ndarray, armature: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """v of Eq 3.12 and a_p (`PrescribedMotion.feedback_acceleration` on the splines' pieces and
    breaks), W_g = -∂L/∂q_r of the `tendons` (MuJoCo's sparse ten_J: values, rownnz, rowadr,
    colind) and the right-hand side M11 v + M_rp a_p - F_r (module docstring): mass = M
    (mj_fullM), M11 = M_rr less the hinge armature; F_r from MuJoCo's qfrc_smooth,
    qfrc_actuator, qfrc_constraint and qfrc_applied: everything but the muscles and the hinge
    rotors' own torque."""
    v = spline_feedback(desired_pieces, desired_breaks, time, qpos[rotation_qpos],
                        qvel[rotation], tracking_rate, timestep)
    a_p = spline_feedback(prescribed_pieces, prescribed_breaks, time, qpos[prescribed_qpos],
                          qvel[prescribed], prescribed_rate, timestep)
    k, n = rotation.size, tendons.size
    moment_arms, required = np.zeros((k, n)), np.empty(k)
    for j in range(n):
        start = rowadr[tendons[j]]
        for entry in range(start, start + rownnz[tendons[j]]):
            for r in range(k):
                if colind[entry] == rotation[r]:
                    moment_arms[r, j] = -tendon_jacobian[entry]
    for r in range(k):
        total = 0.0
        for c in range(k):
            rigid = mass[rotation[r], rotation[c]] - (armature[r] if r == c else 0.0)
            total += rigid * v[c]
        coupling = 0.0
        for c in range(prescribed.size):
            coupling += mass[rotation[r], prescribed[c]] * a_p[c]
        dof = rotation[r]
        others = smooth[dof] - actuator[dof] + constraint[dof] - applied[dof]
        required[r] = total + coupling - others
    return v, a_p, moment_arms, required


@njit(cache=True, error_model="numpy")
def tracked_commands(model: int, data: int, mass: np.ndarray, jacobian: tuple, state: tuple,
                     motion: tuple, qp: tuple, commands: np.ndarray, rows: tuple, time: float,
                     timestep: float, active_set: bool) -> bool:
    """`MuscleTracking._solved_commands` but for ProxSuite, in one call (`model`, `data`: the C
    pointers, `mujoco_c`): M by mj_fullM into `mass`, the problem (`tension_problem`; jacobian
    = ten_J and its sparsity, state = qpos, qvel, qfrc_smooth, qfrc_actuator,
    qfrc_constraint, qfrc_applied, motion = the splines, rates, indices and armature), into
    `rows` (W_g, right-hand side, v, a_p); the hinges' rotor torques A v into qfrc_applied;
    with `active_set`, `active_set_commands` (qp = weights, bounds, actuators, the active set,
    the statistics as `MuscleTracking._stats`, updated), warm and, where that does not
    converge, once more from no active set, into `commands`. Returns whether it converged."""
    mujoco_c.mj_fullM(model, data, mass.ctypes.data)
    ten_j, rownnz, rowadr, colind = jacobian
    qpos, qvel, smooth, actuator, constraint, applied = state
    desired_pieces, desired_breaks, prescribed_pieces, prescribed_breaks, rate, \
        prescribed_rate, tendons, rotation_qpos, rotation, prescribed_qpos, prescribed, \
        armature = motion
    v, a_p, moment_arms, required = tension_problem(
        mass, ten_j, rownnz, rowadr, colind, qpos, qvel, smooth, actuator, constraint, applied,
        time, timestep, desired_pieces, desired_breaks, prescribed_pieces, prescribed_breaks,
        rate, prescribed_rate, tendons, rotation_qpos, rotation, prescribed_qpos, prescribed,
        armature)
    for r in range(rotation.size):
        applied[rotation[r]] = armature[r] * v[r]  # the hinges' own rotors
    rows[0][:, :] = moment_arms
    rows[1][:] = required
    rows[2][:] = v
    rows[3][:] = a_p
    if not active_set:
        return False
    weight, lower, upper, actuators, bounds_state, stats = qp
    for _ in range(2):
        solved, iterations, converged, residual = active_set_commands(
            weight, moment_arms, required, lower, upper, bounds_state, actuators,
            commands.size)
        stats[1] += iterations
        if converged:
            commands[:] = solved
            stats[0] += 1
            stats[2] = max(stats[2], iterations)
            stats[4] = max(stats[4], residual)
            return True
        stats[3] += 1
        bounds_state[:] = FREE
    return False


DONE, UNSOLVED, NOT_FINITE = 0, 1, 2
"""How `tracked_steps` ended."""


@njit(cache=True, error_model="numpy")
def tracked_steps(model: int, data: int, steps: int, time: float, timestep: float,
                  start: tuple, tracking: tuple, clock: np.ndarray, active_set: bool,
                  torque: tuple) -> tuple[int, int]:
    """`steps` whole steps of a `ForwardSimulation` driven by a `MuscleTracking` without the
    cone (`MuscleTracking.advance`; `model`, `data`: the C pointers, `mujoco_c`): per step
    `forward_dynamics.step_start` (start: its arguments after the pointers), the tensions
    every control period (`tracked_commands`, tracking: its arguments; clock: the last
    update's time and the hold, updated) into ctrl, `forward_dynamics.prescribed_torque`
    (torque: its arguments, ctrl first), mj_step2, the time advanced as MuJoCo does. Returns
    (steps done, status): DONE, UNSOLVED (the next step has started and its tensions need
    ProxSuite: the problem is in tracking's buffers) or NOT_FINITE (the contact found a
    non-finite state at the next step)."""
    commands = tracking[5]
    ctrl, torque_arguments = torque[0], torque[1:-3]
    pieces, breaks, rate = torque[-3], torque[-2], torque[-1]
    for step in range(steps):
        if not step_start(model, data, *start):
            return step, NOT_FINITE
        if time >= clock[0] + clock[1]:
            if not tracked_commands(model, data, *tracking, time, timestep, active_set):
                return step, UNSOLVED
            clock[0] = time
        ctrl[:] = commands
        prescribed_torque(model, data, True, *torque_arguments, pieces, breaks, time, rate,
                          timestep)
        mujoco_c.mj_step2(model, data)
        time += timestep
    return steps, DONE


@njit(cache=True, error_model="numpy")
def slide_string_forces(tendon_jacobian: np.ndarray, rownnz: np.ndarray, rowadr: np.ndarray,
                        colind: np.ndarray, tendons: np.ndarray, slide_dofs: np.ndarray,
                        slide_axes: np.ndarray) -> np.ndarray:
    """U (n, 3): the net force on the arm per newton of each of the `tendons`, -∂L/∂q_t along
    the slides' world axes `slide_axes` (rows), from MuJoCo's sparse ten_J (module
    docstring)."""
    slopes = np.zeros((tendons.size, slide_dofs.size))  # -∂L/∂q_t
    for j in range(tendons.size):
        start = rowadr[tendons[j]]
        for entry in range(start, start + rownnz[tendons[j]]):
            for s in range(slide_dofs.size):
                if colind[entry] == slide_dofs[s]:
                    slopes[j, s] = -tendon_jacobian[entry]
    return slopes @ slide_axes


@njit(cache=True, error_model="numpy")
def arm_load(model: int, data: int, qacc: np.ndarray, actuator_force: np.ndarray,
             cfrc_int: np.ndarray, rotation: np.ndarray, v: np.ndarray, prescribed: np.ndarray,
             a_p: np.ndarray, humerus: int) -> np.ndarray:
    """F_arm [N], world: mj_rnePostConstraint's cfrc_int of the humerus at q̈ = (v, a_p, 0)
    without actuator forces (`model`, `data`: the C pointers, `mujoco_c`; qacc,
    actuator_force, cfrc_int: MjData's), both restored after."""
    saved_acceleration, saved_force = qacc.copy(), actuator_force.copy()
    qacc[:] = 0.0
    for r in range(rotation.size):
        qacc[rotation[r]] = v[r]
    for p in range(prescribed.size):
        qacc[prescribed[p]] = a_p[p]
    actuator_force[:] = 0.0
    mujoco_c.mj_rnePostConstraint(model, data)
    load = cfrc_int[humerus, 3:].copy()
    qacc[:], actuator_force[:] = saved_acceleration, saved_force
    return load


@njit(cache=True, error_model="numpy")
def cone_rows(normals: np.ndarray, scapula: np.ndarray, glenoid_axes: np.ndarray,
              strings: np.ndarray, load: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cone rows C f ≥ l of N Rᵀ (U f - F_arm) ≥ 0: the cone's facet `normals` (glenoid
    frame) turned to the world by the scapula's rotation and the glenoid axes, times the
    strings' forces U (n, 3) and the arm load F_arm (world)."""
    world = normals @ (scapula @ glenoid_axes).T
    return world @ strings.T, world @ load


@njit(cache=True, error_model="numpy")
def gram_schmidt_rows(rows: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The equality rows A f = b orthonormalised by an invertible lower-triangular row
    transform (modified Gram–Schmidt, each row orthogonalised twice against the previous
    ones: stable at the Z-Y-Z singularity's nearly equal rows): (T A, T b). Rows dependent on
    the previous ones (norm below 1e-14 of the original) are returned as they are."""
    k = rhs.size
    out, out_rhs = rows.copy(), rhs.copy()
    for r in range(k):
        size = np.sqrt(np.sum(rows[r] ** 2))
        for _ in range(2):
            for p in range(r):
                projection = np.dot(out[p], out[r])
                out[r] -= projection * out[p]
                out_rhs[r] -= projection * out_rhs[p]
        norm = np.sqrt(np.sum(out[r] ** 2))
        if not norm > 1e-14 * size:
            return rows.copy(), rhs.copy()
        out[r] /= norm
        out_rhs[r] /= norm
    return out, out_rhs


@njit(cache=True, error_model="numpy")
def active_set_commands(weight: np.ndarray, moment_arms: np.ndarray, required: np.ndarray,
                        lower: np.ndarray, upper: np.ndarray, state: np.ndarray,
                        actuators: np.ndarray, n_actuators: int
                        ) -> tuple[np.ndarray, int, bool, float]:
    """The tension QP without the cone (weights `weight`, W_g f = required, bounds) by
    `tension_qp.solve_tension_qp` on the Gram–Schmidt rows, warm from (and updating) the
    active set `state`: the actuator commands (n_actuators,; the tensions on `actuators`),
    iterations, convergence and the largest equality residual [N m] of the clipped tensions."""
    rows, rhs = gram_schmidt_rows(moment_arms, required)
    tensions, iterations, converged = solve_tension_qp(weight, rows, rhs, lower, upper, state,
                                                       50)
    tensions, residual = within_bounds(tensions, lower, upper, moment_arms, required)
    commands = np.zeros(n_actuators)
    commands[actuators] = tensions
    return commands, iterations, converged, residual


@njit(cache=True, error_model="numpy")
def within_bounds(x: np.ndarray, lower: np.ndarray, upper: np.ndarray, rows: np.ndarray,
                  rhs: np.ndarray) -> tuple[np.ndarray, float]:
    """x clipped to [lower, upper] and the largest residual |rows x - rhs| it leaves."""
    clipped = np.minimum(np.maximum(x, lower), upper)
    return clipped, np.abs(rows @ clipped - rhs).max()


@njit(cache=True, error_model="numpy")
def orthonormal_rows(rows: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The equality rows A f = b (A: k × n, k ≤ n) orthonormalised by the row transform
    T = S⁻¹ Uᵀ of A = U S Vᵀ, each column of U signed so that its largest entry is positive
    (steady signs from step to step keep ProxSuite's warm start): (T A, T b). Rank-deficient
    rows (singular values below 1e-14 of the largest) are returned as they are."""
    u, singular, _ = np.linalg.svd(rows)
    k = rhs.size
    if singular.size < k or not singular[k - 1] > 1e-14 * singular[0]:
        return rows.copy(), rhs.copy()
    transform = np.empty((k, k))
    for column in range(k):
        sign = np.sign(u[np.argmax(np.abs(u[:, column])), column])
        for row in range(k):
            transform[column, row] = u[row, column] * sign / singular[column]
    return transform @ rows, transform @ rhs


def seat_head(contact: HumeralHeadContact, joint_reaction: np.ndarray,
              max_iterations: int = 50) -> np.ndarray:
    """Head-centre translation [m] (glenoid frame) where the cartilage, labrum and capsule push
    the humerus with `joint_reaction` [N] (glenoid frame; the static equilibrium, head at
    rest): Newton's method on the passive force with central-difference Jacobians (1 µm),
    steps capped at 0.2 mm, from the head pressed 0.1 mm along the load."""
    load = np.asarray(joint_reaction, dtype=float)
    size = float(np.linalg.norm(load))
    if not size > 0:
        raise InvalidParameterError("seat_head needs a nonzero joint reaction")
    gap = contact.glenoid_radius - contact.head_radius
    translation = contact.glenoid_center - (gap + 1e-4) * load / size
    for _ in range(max_iterations):
        residual = contact.evaluate(translation).passive_force - load
        if np.abs(residual).max() < 1e-4 * size:
            return translation
        jacobian = np.column_stack([
            contact.evaluate(translation + step).passive_force
            - contact.evaluate(translation - step).passive_force
            for step in np.eye(3) * 1e-6]) / 2e-6
        step = np.linalg.lstsq(jacobian, -residual, rcond=None)[0]
        translation = translation + step * min(1.0, 2e-4 / max(np.linalg.norm(step), 1e-300))
    raise SolverError(f"no seated head for the joint reaction {np.round(load, 2)} N (glenoid "
                      f"frame) in {max_iterations} Newton steps: the load leaves the socket")


def gh_orientation_error(desired: np.ndarray, actual: np.ndarray) -> np.ndarray:
    """Angle [rad] between the humerus orientations (relative to the scapula) of GH rotation
    samples (n, 3) [plane, elevation, axial rotation]: R = Rz(p) R_-y(e) Rz(a) (SPEC §1). Unlike
    the coordinates it stays meaningful at the Z-Y-Z singularity (elevation 0)."""

    def rotation(q):
        q = np.atleast_2d(q)
        return Rotation.from_euler("ZYZ", np.column_stack([q[:, 0], -q[:, 1], q[:, 2]]))

    return (rotation(desired).inv() * rotation(actual)).magnitude()


def _group(string: str) -> str:
    return string.rsplit("_", 1)[0]


def _checked_muscles(muscles: Sequence[str], mj_model: mujoco.MjModel) -> tuple[str, ...]:
    muscles = tuple(muscles)
    unknown = [g for g in muscles if g not in MUSCLE_GROUPS]
    if unknown or not muscles or len(set(muscles)) != len(muscles):
        raise InvalidParameterError(
            f"muscles {', '.join(unknown) or muscles!r}: need distinct known muscle groups; "
            f"known: {', '.join(MUSCLE_GROUPS)}")
    present = {_group(mj_model.actuator(i).name) for i in range(mj_model.nu)}
    missing = [g for g in muscles if g not in present]
    if missing:
        raise InvalidParameterError(f"the MuJoCo model has no actuators of {', '.join(missing)}"
                                    " (strings named <group>_<k>)")
    for joint in GH_ROTATIONS + PRESCRIBED:
        if mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, joint) < 0:
            raise InvalidParameterError(f"the MuJoCo model has no joint '{joint}': not an "
                                        "export of the shoulder model")
    return muscles


def _narrowed_cone(model: ShoulderModel, margin: float) -> StabilityCone:
    """The SPEC §2 stability cone through `margin` times the fossa radii."""
    glenoid = model.glenoid
    narrowed = dataclasses.replace(
        glenoid, radius_inferior_superior=margin * glenoid.radius_inferior_superior,
        radius_posterior_anterior=margin * glenoid.radius_posterior_anterior)
    return StabilityCone.of(dataclasses.replace(model, glenoid=narrowed), _CONE_FACETS)

