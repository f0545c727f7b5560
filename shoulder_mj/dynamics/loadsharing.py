"""Load sharing: the standard (SLS, Eq 2.12) and EMG-assisted (EALS, Eq 6.6) quadratic programs
per frame of a motion, solved with ProxSuite, the GH joint reaction and its stability (SPEC §2).

Per frame i, with x = [f (strings) [N]; λ_TS; λ_AI [N m]; s (stop reactions) [N m];
r (optional reserves) [N m]]:

    minimise   Σ_k (f_k / (PCSA_k s_k))²  +  w_λ (λ_TS² + λ_AI² + Σ s²)  +  w_r Σ_j r_j²
    subject to τ_ID = W f + J_TSᵀ λ_TS + J_AIᵀ λ_AI + D s + r      (11 equations)
               0 ≤ f_k ≤ K PCSA_k s_k  (EALS: (1 - ε) F_T,k ≤ f_k ≤ (1 + ε) F_T,k, k with EMG)
               λ ≥ 0                   (the thorax can only push the scapula outward)
               s ≥ 0                   (D's columns are zero for stops the posture is off)
               N_j · (-JRF(x)) ≥ 0     (GH stability: the JRF inside the glenoid cone)

PCSA_k [cm²] is the string's share of its group's PCSA. s_k is the string's strength at its
length (`strength="force-length"`, the default): s_k = f_L(l̃_M) cos α of the Hill model (SPEC §5,
Eq 5.2-5.3, De Groote et al. 2016) with the tendon at its slack length, l̃_M cos α = (l_MT - l_TS)
/ l_MO and l̃_M sin α = sin α_O, so K PCSA_k s_k is the most the fully active fibres pull along
the tendon at this posture and the cost is the sum of squared activations (Σ a², the criterion
of OpenSim's Static Optimization with muscle physiology, Anderson & Pandy 2001, J Biomech 34:153,
as Seth et al. 2019 use it on the TSM). `strength="constant"` (s_k = 1) is Eq 2.12 as the thesis
prints it, the sum of squared stresses with f_max = K PCSA at every length: measured in
benchmarks/README_loadsharing.md (issue 25), it lets the acromial deltoid carry the arm at
lengths where its fibres cannot and puts the unloaded GH reaction at 34 % BW, below every
in-vivo-validated model. s_k ≥ MIN_STRENGTH keeps the Hessian bounded. The fibres' passive force
is not added. The multiplier weight w_λ = 1e-6 (N/cm²)² / (N m)² only makes the Hessian
positive definite: a λ of 10 N m costs as much as a stress of 0.01 N/cm². Reserves (one torque
per coordinate, off by default) cost w_r = 1e4 (N/cm²)² / (N m)²: 1 N m of reserve costs as much
as one string at 100 N/cm², three times the specific tension K, so muscles carry all they can.

Solving: each frame is first tried from the previous frame's active set (`FrameQP.certified`:
exact solves of the equality-constrained QP on the set, up to ACTIVE_SET_UPDATES primal-dual
updates, accepted only when the KKT conditions certify the optimum); otherwise ProxSuite solves
it, warm-started from the previous frame, and its solution is re-solved exactly on ProxSuite's
active set (`FrameQP.polished`). ProxSuite's status is read after every call, and a failure is
classified by a linear program (`frame_lp`): infeasible, and why, or not converged.

Stop reactions: τ_ID is already net of the stops' smooth moments (`inverse_dynamics`); a joint
resting on a stop (`passive.resting_stops`) can in addition take any moment in the stop's
direction (D = `passive.stop_directions`: +1 lower stop, -1 upper), the rigid limit of the stop,
so the muscles do not hold an extended elbow. They act within the arm and add no force to the JRF.

Sign of λ: Φ = (p - c)ᵀ E (p - c) - 1 grows outward, the generalized force Jᵀ λ (J = ∂Φ/∂q) is
that of the Cartesian force λ ∇Φ(p) = 2 λ E (p - c) at p, so λ ≥ 0 is a push along the outward
normal (tests/test_loadsharing.py checks this against Pinocchio's external-force dynamics).
"""

from __future__ import annotations

import json
import time as clock
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import proxsuite
from scipy.optimize import linprog

from shoulder_mj.choices import STRENGTHS
from shoulder_mj.errors import InvalidParameterError, ModelDataError, SolverError
from shoulder_mj.dynamics.inverse_dynamics import InverseDynamics, InverseDynamicsResult, PointLoad
from shoulder_mj.dynamics.joint_reaction import (ArmStringForces, StabilityCone, glenoid_axes,
                                                 glenoid_intersection)
from shoulder_mj.model.definition import ShoulderModel
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.dynamics.musculotendon import HillMuscle, active_force_length
from shoulder_mj.names import COORDINATES
from shoulder_mj.model.passive import resting_stops, stop_directions
from shoulder_mj.io.figures import pyplot, save_figure
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.io.storage import Storage, write_storage

MULTIPLIER_WEIGHT = 1e-6  # w_λ [(N/cm²)² / (N m)²]
RESERVE_WEIGHT = 1e4  # w_r [(N/cm²)² / (N m)²]
EQUILIBRIUM_TOLERANCE = 1e-6  # relative: ‖τ_ID - [W Jᵀ I] x‖∞ / max(‖τ_ID‖∞, 1 N m)
EPSILON_MAX = 100.0  # largest EALS ε considered: SPEC §2 takes the smallest ε that keeps every
# frame feasible, which is finite wherever the EMG strings needed have F_T > 0; a cap of 5 left
# frames of the real trials (issue 24) unsolved that need ε 5-9 (envelopes at 1-3 % of peak)
MIN_STRENGTH = 0.05  # floor of s_k: f_L falls below it only under l̃_M ≈ 0.45 or above 1.8
EPSILON_MARGIN = 0.1  # the LP's smallest ε_t plus EPSILON_MARGIN (1 + ε_t): the upper EMG bounds
# (1 + ε) F_T then clear the threshold's by this fraction. At ε_t the frame that sets it has one
# feasible point, whose forces the constraints choose and not the criterion: the real trials'
# EALS jumped there (Seth 2019 ABD22, frame 562: JRF 678, 1355, 860 N at 10 ms steps, a true
# optimum) and ProxSuite stalled on it; EALS on every frame of the 12 trials had 102 frames with a
# jump > 5 %BW at a margin of 0.001, 51 at 0.1 (48 SHRUG23's fast movement; docs/loadsharing.md)
MAX_ITERATIONS = 100  # ProxSuite outer (and inner) iterations per QP; feasible frames take < 40
ACTIVE_SET_UPDATES = 4  # trials from the previous frame's active set before ProxSuite
_DUAL_ACTIVE = 1e-12  # ProxSuite multipliers: active ones are ≥ 1e-2, inactive ≤ 1e-30
_QP = proxsuite.proxqp
_STATUS = {_QP.PROXQP_SOLVED: "solved", _QP.PROXQP_MAX_ITER_REACHED: "no convergence",
           _QP.PROXQP_PRIMAL_INFEASIBLE: "primal infeasible",
           _QP.PROXQP_DUAL_INFEASIBLE: "dual infeasible",
           _QP.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: "closest primal feasible",
           _QP.PROXQP_NOT_RUN: "not run"}


def group_of(string: str) -> str:
    """Muscle group of a string name `<group>_<k>`."""
    return string.rsplit("_", 1)[0]


@dataclass(frozen=True)
class TendonForces:
    """Tendon forces F_T [N] (n_frames, len(strings)) of the strings with EMG (SPEC §2, Eq 6.6)."""

    strings: tuple[str, ...]
    forces: np.ndarray


@dataclass(frozen=True)
class MotionMechanics:
    """What the load-sharing QPs need at every frame: inverse dynamics, moment arms W (n, 11,
    n_strings) [m], constraint Jacobians (n, 2, 11) [1/rad], the net force of each string per
    newton of tension on the arm (n, n_strings, 3), the glenoid axes (n, 3, 3), thorax frame, and
    the strings' strength s_k (n, n_strings) (module docstring)."""

    dynamics: InverseDynamicsResult
    moment_arms: np.ndarray
    constraint_jacobian: np.ndarray
    arm_force_per_tension: np.ndarray
    glenoid_axes: np.ndarray
    strength: np.ndarray

    @property
    def frames(self) -> int:
        return self.dynamics.time.size


@dataclass(frozen=True)
class ActiveSet:
    """Masks of the variables on their lower / upper bound and of the cone facets at their limit."""

    on_lower: np.ndarray
    on_upper: np.ndarray
    on_facet: np.ndarray

    @property
    def on_bound(self) -> np.ndarray:
        return self.on_lower | self.on_upper


@dataclass(frozen=True)
class FrameQP:
    """One frame's QP: min ½ xᵀ diag(hessian) x s.t. equality x = torques, cone x ≤ cone_upper,
    lower ≤ x ≤ upper; JRF(x) = jrf_matrix x + jrf_offset [N], thorax frame (SPEC §2)."""

    hessian: np.ndarray
    equality: np.ndarray
    torques: np.ndarray
    cone: np.ndarray
    cone_upper: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    jrf_matrix: np.ndarray
    jrf_offset: np.ndarray

    def equilibrium_residual(self, x: np.ndarray) -> float:
        """‖τ_ID - [W Jᵀ I] x‖∞ / max(‖τ_ID‖∞, 1 N m) (relative)."""
        scale = max(float(np.abs(self.torques).max()), 1.0)
        return float(np.abs(self.equality @ x - self.torques).max()) / scale

    def active_set(self, x: np.ndarray, tolerance: float = 1e-9) -> ActiveSet:
        """The constraints x meets with equality, to `tolerance` [N, N m] (exact for polished x)."""
        return ActiveSet(x <= self.lower + tolerance, x >= self.upper - tolerance,
                         self.cone @ x >= self.cone_upper - tolerance)

    def kkt_step(self, active: ActiveSet, bound_step: np.ndarray,
                 rhs_step: np.ndarray) -> np.ndarray:
        """Change of x for a change of the active constraints (SPEC §2, Eq 4.8, dq = M⁻¹ N dx):
        variables on a bound move by bound_step, the right-hand sides of [equality; active facets]
        by rhs_step, and the free variables solve the KKT system
        [[H_f, G_fᵀ], [G_f, 0]] [dx_f; dν] = [0; rhs_step - G_b dx_b]. With H diagonal that is
        the least-norm solution of (G_f H_f^-½) y = rhs, dx_f = H_f^-½ y, computed by an SVD
        (stable where rows are nearly dependent, near gh_elevation = 0)."""
        rows = np.vstack([self.equality, self.cone[active.on_facet]])
        free = ~active.on_bound
        step = np.where(active.on_bound, bound_step, 0.0)
        scale = 1.0 / np.sqrt(self.hessian[free])
        rhs = rhs_step - rows[:, active.on_bound] @ step[active.on_bound]
        step[free] = scale * np.linalg.lstsq(rows[:, free] * scale, rhs, rcond=1e-10)[0]
        return step

    def _on_active_set(self, active: ActiveSet) -> tuple[np.ndarray, bool]:
        """The minimiser with `active` held with equality and whether it meets every
        constraint (to round-off)."""
        base = np.where(active.on_lower, self.lower, np.where(active.on_upper, self.upper, 0.0))
        rhs = np.concatenate([self.torques, self.cone_upper[active.on_facet]])
        rhs -= np.vstack([self.equality, self.cone[active.on_facet]]) @ base
        x = base + self.kkt_step(active, np.zeros_like(base), rhs)
        slack = 1e-9 * max(1.0, float(np.abs(x).max()))
        feasible = bool(np.all(x >= self.lower - slack) and np.all(x <= self.upper + slack)
                        and np.all(self.cone @ x <= self.cone_upper + slack))
        return x, feasible

    def polished(self, x: np.ndarray, active: ActiveSet) -> np.ndarray:
        """The QP's solution for this active set (bounds met exactly, equilibrium to round-off);
        x itself if that point leaves the feasible set (the active set was wrong)."""
        candidate, feasible = self._on_active_set(active)
        return candidate if feasible else x

    def certified(self, guess: ActiveSet, updates: int) -> np.ndarray | None:
        """The solution found from the active set `guess` (the previous frame's), else None.

        At each of up to `updates` trials the point of `polished` is checked against the KKT
        conditions: equilibrium to EQUILIBRIUM_TOLERANCE (as every other frame), every
        constraint met, multipliers (from stationarity) ≥ 0 on active facets
        and pressing onto the active bounds; they certify the optimum of this convex QP. A
        failed trial adds the violated constraints to the set and drops those whose multipliers
        have the wrong sign (a primal-dual active-set step)."""
        active = guess
        for _ in range(updates):
            x, _ = self._on_active_set(active)
            rows = np.vstack([self.equality, self.cone[active.on_facet]])
            gradient = self.hessian * x
            free = ~active.on_bound
            nu = np.linalg.lstsq(rows[:, free].T, -gradient[free], rcond=None)[0]
            reduced = gradient + rows.T @ nu  # minus the bound multipliers; 0 on free variables
            tolerance = 1e-9 * max(1.0, float(np.abs(gradient).max()))
            slack = 1e-9 * max(1.0, float(np.abs(x).max()))
            facet_duals = np.zeros(self.cone.shape[0])
            facet_duals[active.on_facet] = nu[len(self.torques):]
            lower = (active.on_lower & (reduced >= -tolerance)) | (x < self.lower - slack)
            upper = (active.on_upper & (reduced <= tolerance)) | (x > self.upper + slack)
            facet = ((active.on_facet & (facet_duals >= -tolerance))
                     | (self.cone @ x > self.cone_upper + slack))
            if (np.array_equal(lower, active.on_lower) and np.array_equal(upper, active.on_upper)
                    and np.array_equal(facet, active.on_facet)):
                certified = (np.all(np.abs(reduced[free]) <= tolerance)
                             and self.equilibrium_residual(x) <= EQUILIBRIUM_TOLERANCE)
                return x if certified else None
            active = ActiveSet(lower, upper, facet)
        return None


def frame_lp(p: FrameQP, cone: bool = True, emg: tuple[np.ndarray, np.ndarray] | None = None):
    """HiGHS (SciPy) linear program on a frame's constraints: a feasibility problem, or with
    emg = (columns, F_T) the smallest ε with (1 - ε) F_T ≤ x_k ≤ (1 + ε) F_T on those columns
    (SPEC §2, Eq 6.6; their own bounds relaxed to x_k ≥ 0), variables [x; ε]. Exact where
    ProxSuite's infeasibility test is not: on these QPs it often runs out of iterations."""
    n = p.hessian.size
    bounds = np.column_stack([p.lower, p.upper])
    a_eq, b_eq = p.equality, p.torques
    a_ub, b_ub = (p.cone, p.cone_upper) if cone else (p.cone[:0], p.cone_upper[:0])
    objective = np.zeros(n)
    if emg is not None:
        columns, forces = emg
        rows = np.zeros((2 * columns.size, n + 1))
        index = np.arange(columns.size)
        rows[index, columns], rows[index, n] = -1.0, -forces  # -x_k - ε F ≤ -F
        rows[columns.size + index, columns], rows[columns.size + index, n] = 1.0, -forces
        a_ub = np.vstack([np.hstack([a_ub, np.zeros((a_ub.shape[0], 1))]), rows])
        b_ub = np.concatenate([b_ub, -forces, forces])
        a_eq = np.hstack([a_eq, np.zeros((a_eq.shape[0], 1))])
        bounds[columns] = (0.0, np.inf)
        bounds = np.vstack([bounds, [0.0, EPSILON_MAX]])
        objective = np.eye(n + 1)[n]
    return linprog(objective, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=bounds,
                   method="highs")


class QPSolver:
    """A ProxSuite dense QP for FrameQPs of one shape, warm-started from the previous solve.

    ProxSuite gets the equality rows whitened (Σ⁻¹ Uᵀ from their SVD, dependent rows dropped):
    near gh_elevation = 0 the plane-of-elevation and axial-rotation rows are nearly parallel
    (one shared axis) and, as given, make ProxSuite declare feasible frames infeasible. Its
    proximal parameters are reset to their defaults at every frame: a warm start that keeps the
    previous frame's small ones fails on many frames.
    """

    def __init__(self, variables: int, equalities: int, facets: int, warm_start: bool = True):
        self.qp = _QP.dense.QP(variables, equalities, facets, True,
                               _QP.dense.HessianType.Diagonal)
        self.qp.settings.eps_abs = 1e-9
        self.qp.settings.eps_rel = 0.0
        self.qp.settings.max_iter = MAX_ITERATIONS
        self.qp.settings.max_iter_in = MAX_ITERATIONS
        self.warm_start = warm_start
        self.started = False

    def solve(self, p: FrameQP) -> tuple[np.ndarray, str, ActiveSet]:
        """x, the status and the active set from ProxSuite's multipliers (non-zero: active)."""
        u, singular, vt = np.linalg.svd(p.equality, full_matrices=False)
        kept = singular > 1e-9 * singular[0]
        rows, rhs = np.zeros_like(p.equality), np.zeros_like(p.torques)  # dropped rows: 0 = 0
        rows[:kept.sum()] = vt[kept]
        rhs[:kept.sum()] = (u.T @ p.torques)[kept] / singular[kept]
        data = dict(A=rows, b=rhs, C=p.cone, l=np.full(p.cone.shape[0], -np.inf),
                    u=p.cone_upper, l_box=p.lower, u_box=p.upper)
        if self.started:
            settings = self.qp.settings
            self.qp.update(H=np.diag(p.hessian), **data, mu_eq=settings.default_mu_eq,
                           mu_in=settings.default_mu_in)
        else:
            self.qp.init(np.diag(p.hessian), np.zeros(p.hessian.size), **data)
        self.qp.solve()
        if self.warm_start and not self.started:
            # only once a result exists: warm-starting the first solve crashes ProxSuite 0.8
            self.qp.settings.initial_guess = _QP.WARM_START_WITH_PREVIOUS_RESULT
        self.started = True
        results = self.qp.results
        facets = p.cone.shape[0]
        z_cone, z_box = results.z[:facets], results.z[facets:]
        active = ActiveSet(z_box < -_DUAL_ACTIVE, z_box > _DUAL_ACTIVE, z_cone > _DUAL_ACTIVE)
        return results.x.copy(), _STATUS[results.info.status], active


@dataclass(frozen=True)
class LoadSharingResult:
    """Load sharing along a motion (SPEC §2). Arrays have one row per frame; NaN rows where the
    QP failed (`status` says why). Thorax frame, N, N m, rad.

    forces (n, n_strings) string tensions f [N]; multipliers (n, 2) λ_TS, λ_AI [N m] (≥ 0: the
    thorax pushes the scapula out); stop_reactions (n, 2 n_stops) [N m] of the lower and upper
    stop of each of the model's joint_stops (≥ 0, zero off the stops); passive (n, 11) the
    generalized force of the stops [N m]: their smooth moment τ_passive (`inverse_dynamics`)
    plus their reactions D s, so that τ_ID + τ_passive = W f + Jᵀ λ + passive + reserves;
    stop_coordinates the coordinates that have a stop (the others' passive is 0); reserves
    (n, 11) reserve torques [N m] (zeros when off);
    joint_reaction (n, 3) the force on the humerus from the scapula [N], thorax frame, and
    joint_reaction_glenoid its inferior→superior, posterior→anterior, lateral→medial components;
    foci (n, 2) [m] and stability_ratio (n,) (Eq 6.7); elevation (n,) humerothoracic [rad];
    residual (n,) relative equilibrium residual; epsilon: EALS ε (a float, per-frame array, or
    None for SLS); seconds_per_frame: wall time of the whole analysis per frame; body_weight
    [N]; fossa_radii a_IS, a_PA [m].
    """

    method: str
    time: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray
    string_names: tuple[str, ...]
    forces: np.ndarray
    multipliers: np.ndarray
    stop_reactions: np.ndarray
    passive: np.ndarray
    stop_coordinates: tuple[str, ...]
    reserves: np.ndarray
    joint_reaction: np.ndarray
    joint_reaction_glenoid: np.ndarray
    foci: np.ndarray
    stability_ratio: np.ndarray
    elevation: np.ndarray
    residual: np.ndarray
    status: tuple[str, ...]
    epsilon: float | np.ndarray | None
    seconds_per_frame: float
    body_weight: float
    hand_load_kg: float
    fossa_radii: tuple[float, float]

    @property
    def failures(self) -> list[tuple[int, float, str]]:
        """(frame index, time [s], reason) of every frame without a solution."""
        return [(i, float(self.time[i]), s) for i, s in enumerate(self.status) if s != "solved"]

    @property
    def groups(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(group_of(s) for s in self.string_names))

    @property
    def group_forces(self) -> np.ndarray:
        """Sum of each group's string tensions (n, n_groups) [N], `groups` order."""
        index = [self.groups.index(group_of(s)) for s in self.string_names]
        out = np.zeros((self.time.size, len(self.groups)))
        np.add.at(out.T, index, self.forces.T)
        return out

    @property
    def jrf(self) -> np.ndarray:
        """JRF magnitude (n,) [N]."""
        return np.linalg.norm(self.joint_reaction, axis=1)

    def summary(self) -> dict:
        """The numbers of summary.json (SPEC §2 results, degrees and %BW for people)."""
        jrf = self.jrf
        solved = np.isfinite(jrf)
        peak = int(np.nanargmax(jrf)) if solved.any() else None
        ratio = self.stability_ratio[np.isfinite(self.stability_ratio)]
        epsilon = self.epsilon
        return {
            "method": self.method,
            "epsilon": epsilon.tolist() if isinstance(epsilon, np.ndarray) else epsilon,
            "frames": int(self.time.size),
            "solved_frames": int(solved.sum()),
            "failed_frames": [{"frame": i, "time_s": t, "reason": r} for i, t, r in self.failures],
            "max_equilibrium_residual": float(np.nanmax(self.residual)) if solved.any() else None,
            "seconds_per_frame": self.seconds_per_frame,
            "strings": len(self.string_names),
            "hand_load_kg": self.hand_load_kg,
            "body_weight_n": self.body_weight,
            "jrf_peak_n": None if peak is None else float(jrf[peak]),
            "jrf_peak_bw": None if peak is None else float(jrf[peak] / self.body_weight),
            "jrf_peak_elevation_deg": None if peak is None else float(np.degrees(
                self.elevation[peak])),
            "stability_ratio_min": float(ratio.min()) if ratio.size else None,
            "stability_ratio_max": float(ratio.max()) if ratio.size else None,
            "reserve_peak_nm": float(np.nanmax(np.abs(self.reserves))) if solved.any() else None,
        }

    def write(self, directory: str | Path) -> dict[str, Path]:
        """muscle_forces.sto, group_forces.sto, joint_reaction.sto, summary.json in directory;
        muscle_forces.sto holds every generalized force of the equilibrium (λ, f, reserves,
        ``passive_<coordinate>`` per coordinate with a stop), so it can be re-checked."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        units = {"units": "time s; angles rad; speeds rad/s; accelerations rad/s2; forces N; "
                 "lambda, reserves and passive N m", "method": self.method,
                 "hand_load_kg": repr(self.hand_load_kg)}
        kinematics = ([*COORDINATES] + [f"{c}_speed" for c in COORDINATES]
                      + [f"{c}_accel" for c in COORDINATES])
        reserves = [f"{c}_reserve" for c in COORDINATES] if np.any(self.reserves) else []
        stopped = [COORDINATES.index(c) for c in self.stop_coordinates]
        tables = {
            "muscle_forces.sto": (
                ["time", *kinematics, "lambda_TS", "lambda_AI", *self.string_names, *reserves,
                 *(f"passive_{c}" for c in self.stop_coordinates)],
                [self.time[:, None], self.q, self.qdot, self.qddot, self.multipliers,
                 self.forces] + ([self.reserves] if reserves else []) + [self.passive[:, stopped]]),
            "group_forces.sto": (["time", *self.groups], [self.time[:, None], self.group_forces]),
            "joint_reaction.sto": (
                ["time", "jrf_x", "jrf_y", "jrf_z", "jrf", "jrf_bw", "jrf_is", "jrf_pa", "jrf_ml",
                 "focus_is", "focus_pa", "stability_ratio", "elevation", "residual"],
                [self.time[:, None], self.joint_reaction, self.jrf[:, None],
                 (self.jrf / self.body_weight)[:, None], self.joint_reaction_glenoid, self.foci,
                 self.stability_ratio[:, None], self.elevation[:, None], self.residual[:, None]]),
        }
        paths = {}
        for name, (columns, blocks) in tables.items():
            paths[name] = out / name
            write_storage(paths[name], Storage(tuple(columns), np.hstack(blocks), False,
                                               Path(name).stem, units))
        paths["summary.json"] = out / "summary.json"
        paths["summary.json"].write_text(json.dumps(self.summary(), indent=2) + "\n")
        return paths

    def plot(self, directory: str | Path) -> dict[str, Path]:
        """jrf.png (JRF vs elevation), group_forces.png, glenoid_stability.png (SR, foci)."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        return {"jrf.png": _plot_jrf(self, out / "jrf.png"),
                "group_forces.png": _plot_group_forces(self, out / "group_forces.png"),
                "glenoid_stability.png": _plot_stability(self, out / "glenoid_stability.png")}


@dataclass(frozen=True)
class Sensitivity:
    """First-order change of an EALS solution for a change of the EMG tendon forces (SPEC §2,
    Eq 4.8): forces (n, n_strings) [N], joint_reaction (n, 3) [N] thorax frame, jrf (n,) [N]."""

    forces: np.ndarray
    joint_reaction: np.ndarray
    jrf: np.ndarray


class LoadSharing:
    """SLS and EALS along motions for one model (SPEC §2).

    paths: the model's exported MJCF (3-DOF GH) as `MusclePaths`; hand_load_kg: a mass held at
    `inverse_dynamics.hand_point`; loads: other external point forces; stability: the GH cone
    constraint with cone_facets facets; reserves: one reserve torque per coordinate;
    active_set_updates: trials from the previous frame's active set (`FrameQP.certified`)
    before ProxSuite is called, 0 for ProxSuite at every frame (same solutions, 2-15× slower).
    """

    def __init__(self, model: ShoulderModel, paths: MusclePaths, skeleton: Skeleton | None = None,
                 *, hand_load_kg: float = 0.0, loads: Sequence[PointLoad] = (),
                 stability: bool = True, cone_facets: int = 16, reserves: bool = False,
                 reserve_weight: float = RESERVE_WEIGHT,
                 multiplier_weight: float = MULTIPLIER_WEIGHT,
                 active_set_updates: int = ACTIVE_SET_UPDATES, strength: str = "force-length"):
        for name, weight in (("reserve_weight", reserve_weight),
                             ("multiplier_weight", multiplier_weight)):
            if not (np.isfinite(weight) and weight > 0):
                raise InvalidParameterError(f"{name} must be > 0, got {weight!r}")
        if isinstance(active_set_updates, bool) or not isinstance(active_set_updates, int) \
                or active_set_updates < 0:
            raise InvalidParameterError(f"active_set_updates must be an integer ≥ 0, got "
                                        f"{active_set_updates!r}")
        if strength not in STRENGTHS:
            raise InvalidParameterError(f"strength must be one of {', '.join(STRENGTHS)}, got "
                                        f"{strength!r}")
        paths.lengths(np.zeros(len(COORDINATES)))  # the MJCF must be this model's export
        for code in ("GH", "TS", "RS"):
            site = paths.mj_data.site_xpos[paths.mj_model.site(f"landmark_{code}").id]
            if np.abs(site - model.landmarks[code]).max() > 1e-6:
                raise ModelDataError(f"the MJCF's landmark {code} is at {site} m at rest, the "
                                     f"model's at {model.landmarks[code]} m: export this model")
        self.model = model
        self.paths = paths
        self.skeleton = skeleton if skeleton is not None else Skeleton(model)
        self.dynamics = InverseDynamics(self.skeleton, hand_load_kg, loads)
        self.arm_forces = ArmStringForces(paths.mj_model)
        self.cone = StabilityCone.of(model, cone_facets) if stability else None
        self.reserves = reserves
        self.active_set_updates = active_set_updates
        self.string_names = paths.string_names
        groups = [group_of(s) for s in self.string_names]
        unknown = sorted({g for g in groups if g not in model.muscles})
        if unknown:
            raise ModelDataError(f"strings of unknown muscle groups in the MJCF: "
                                 f"{', '.join(unknown)}; the model has {', '.join(model.muscles)}")
        self.pcsa = np.array([model.muscles[g].pcsa_cm2 / groups.count(g) for g in groups])
        self.max_force = model.specific_tension * self.pcsa  # K · PCSA [N]
        self.strength = strength
        muscles = [model.muscles[g] for g in groups]
        self._optimal = np.array([m.optimal_fiber_length for m in muscles])
        self._slack = np.array([m.tendon_slack_length for m in muscles])
        self._sin_pennation = np.sin([m.pennation_at_optimal for m in muscles])
        self.stop_directions = stop_directions(model.joint_stops)
        stops = self.stop_directions.shape[1]
        extra = [multiplier_weight] * (2 + stops) + [reserve_weight] * (len(COORDINATES) * reserves)
        self.hessian = np.concatenate([self.pcsa**-2.0, extra])
        self.body_weight = float(model.subject["weight_kg"]) * 9.81

    # --- assembling ------------------------------------------------------------------------

    def mechanics(self, time, q, qdot, qddot) -> MotionMechanics:
        """Inverse dynamics, moment arms, constraint Jacobians and string forces on the arm."""
        dynamics = self.dynamics.along(time, q, qdot, qddot)
        n, strings = dynamics.time.size, len(self.string_names)
        arms = np.empty((n, len(COORDINATES), strings))
        jacobians = np.empty((n, 2, len(COORDINATES)))
        per_tension = np.empty((n, strings, 3))
        lengths = np.empty((n, strings))
        for i, posture in enumerate(dynamics.q):
            arms[i] = self.paths.moment_arms(posture)  # leaves the path points in mj_data
            per_tension[i] = self.arm_forces(self.paths.mj_data).force
            lengths[i] = self.paths.mj_data.ten_length[self.paths.string_tendons]
            jacobians[i] = self.skeleton.constraint_jacobian(posture)
        return MotionMechanics(dynamics, arms, jacobians, per_tension,
                               glenoid_axes(self.model, dynamics.scapula_rotation),
                               self.string_strength(lengths))

    def string_strength(self, lengths: np.ndarray) -> np.ndarray:
        """s_k (module docstring) of the strings at musculotendon lengths l_MT (..., n_strings)
        [m]: f_L(l̃_M) cos α with a tendon at slack length (Eq 5.2-5.3), at least MIN_STRENGTH;
        1 with strength="constant"."""
        if self.strength == "constant":
            return np.ones_like(lengths)
        depth = np.maximum(lengths - self._slack, 0.0) / self._optimal  # l̃_M cos α
        fiber = np.sqrt(depth**2 + self._sin_pennation**2)  # l̃_M
        with np.errstate(invalid="ignore", divide="ignore"):
            cosine = np.where(fiber > 0.0, depth / fiber, 0.0)
        return np.maximum(active_force_length(fiber) * cosine, MIN_STRENGTH)

    def frame_qp(self, mech: MotionMechanics, i: int, lower: np.ndarray | None = None,
                 upper: np.ndarray | None = None, reserves: bool = True) -> FrameQP:
        """Frame i's QP; lower/upper: string force bounds [N] (default 0 and K · PCSA);
        reserves False holds the reserve torques (if any) at 0."""
        strings = len(self.string_names)
        strength = mech.strength[i]
        resting = resting_stops(self.model.joint_stops, mech.dynamics.q[i])
        columns = [mech.moment_arms[i], mech.constraint_jacobian[i].T,
                   self.stop_directions * resting]  # a stop off its posture acts on nothing
        bounds_low = [np.zeros(strings) if lower is None else lower, np.zeros(2 + resting.size)]
        bounds_up = [self.max_force * strength if upper is None else upper,
                     np.full(2 + resting.size, np.inf)]
        if self.reserves:
            columns.append(np.eye(len(COORDINATES)))
            limit = np.inf if reserves else 0.0
            bounds_low.append(np.full(len(COORDINATES), -limit))
            bounds_up.append(np.full(len(COORDINATES), limit))
        equality = np.hstack(columns)
        jrf_matrix = np.zeros((3, equality.shape[1]))
        jrf_matrix[:, :strings] = -mech.arm_force_per_tension[i].T
        jrf_offset = mech.dynamics.arm_force[i]
        if self.cone is None:
            cone, cone_upper = np.zeros((0, equality.shape[1])), np.zeros(0)
        else:  # normals · (-JRF) ≥ 0, normals in thorax components
            normals = self.cone.normals @ mech.glenoid_axes[i].T
            cone, cone_upper = normals @ jrf_matrix, -normals @ jrf_offset
        hessian = self.hessian.copy()
        hessian[:strings] = (self.pcsa * strength) ** -2.0
        return FrameQP(hessian, equality, mech.dynamics.torques[i], cone, cone_upper,
                       np.concatenate(bounds_low), np.concatenate(bounds_up), jrf_matrix,
                       jrf_offset)

    def _solver(self, warm_start: bool) -> QPSolver:
        facets = 0 if self.cone is None else self.cone.normals.shape[0]
        return QPSolver(self.hessian.size, len(COORDINATES), facets, warm_start)

    def _solve(self, solver: QPSolver, p: FrameQP) -> tuple[np.ndarray, str, ActiveSet]:
        """solver.solve, retried cold when it fails: a warm start from a failed or distant
        problem can mislead ProxSuite."""
        x, status, active = solver.solve(p)
        if status != "solved":
            x, status, active = self._solver(warm_start=False).solve(p)
        return x, status, active

    def _solve_frame(self, solver: QPSolver, p: FrameQP) -> tuple[np.ndarray, str]:
        """Polished x and "solved", or NaNs and the reason: ProxSuite's status is read at every
        frame; a failure is classified by a linear program (`frame_lp`)."""
        x, status, active = self._solve(solver, p)
        if status == "solved":
            x = p.polished(x, active)
            if p.equilibrium_residual(x) > EQUILIBRIUM_TOLERANCE:
                status = f"inaccurate: equilibrium residual {p.equilibrium_residual(x):.1e}"
        elif frame_lp(p).status == 2:
            status = ("infeasible: no muscle forces keep the JRF inside the glenoid cone"
                      if p.cone.shape[0] and frame_lp(p, cone=False).status == 0
                      else "infeasible: the muscles cannot carry the joint torques")
        else:
            status = f"ProxSuite: {status} on a feasible frame"
        if status != "solved":
            x = np.full_like(x, np.nan)
        return x, status

    # --- EMG-assisted bounds ---------------------------------------------------------------

    def _emg_columns(self, tendon_forces: TendonForces, frames: int
                     ) -> tuple[np.ndarray, np.ndarray]:
        """Column of each EMG string and its validated forces (frames, m) [N]."""
        unknown = [s for s in tendon_forces.strings if s not in self.string_names]
        if unknown:
            groups = ", ".join(dict.fromkeys(map(group_of, self.string_names)))
            raise InvalidParameterError(f"tendon forces for unknown strings {', '.join(unknown)};"
                                        f" strings are named <group>_<k>, groups: {groups}")
        forces = np.array(tendon_forces.forces, dtype=float)
        if forces.shape != (frames, len(tendon_forces.strings)):
            raise InvalidParameterError(
                f"tendon forces have shape {forces.shape}; expected ({frames}, "
                f"{len(tendon_forces.strings)}): one row per frame, one column per EMG string")
        bad = np.argwhere(~(np.isfinite(forces) & (forces >= 0.0)))
        if bad.size:
            i, k = bad[0]
            raise InvalidParameterError(f"tendon force of {tendon_forces.strings[k]} at frame {i} "
                                        f"is {forces[i, k]!r}; it must be a force ≥ 0 N")
        return np.array([self.string_names.index(s) for s in tendon_forces.strings],
                        dtype=int), forces

    def _string_bounds(self, columns: np.ndarray, forces: np.ndarray, epsilon: float,
                       strength: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Eq 6.6 bounds of one frame: (1 ∓ ε) F_T for EMG strings (the lower one at least 0),
        0 and K · PCSA · s_k for the others."""
        lower, upper = np.zeros(len(self.string_names)), self.max_force * strength
        lower[columns] = np.maximum(0.0, (1.0 - epsilon) * forces)
        upper[columns] = (1.0 + epsilon) * forces
        return lower, upper

    def minimal_epsilon(self, mech: MotionMechanics, tendon_forces: TendonForces
                        ) -> np.ndarray:
        """Each frame's smallest feasible ε (SPEC §2, Eq 6.6), reserves held at 0, from a linear
        program (`frame_lp`) plus EPSILON_MARGIN (1 + ε); NaN where no ε ≤ EPSILON_MAX is
        feasible.
        The feasible set grows with ε, so the motion's smallest ε is the largest of these."""
        columns, forces = self._emg_columns(tendon_forces, mech.frames)
        out = np.full(mech.frames, np.nan)
        for i in range(mech.frames):
            lp = frame_lp(self.frame_qp(mech, i, reserves=False), emg=(columns, forces[i]))
            if lp.status == 0:
                out[i] = min(lp.x[-1] + EPSILON_MARGIN * (1.0 + lp.x[-1]), EPSILON_MAX)
        return out

    # --- solving ---------------------------------------------------------------------------

    def sls(self, time, q, qdot, qddot, *, strict: bool = True,
            progress: Callable[[int, int], None] | None = None) -> LoadSharingResult:
        """Standard load sharing (SPEC §2, Eq 2.12) at every frame of a motion: time (n,) [s],
        q [rad], qdot [rad/s], qddot [rad/s²] (n, 11) in COORDINATES order. strict: raise
        SolverError (with the partial result as .result) when a frame has no solution."""
        mech = self.mechanics(time, q, qdot, qddot)
        return self._solve_motion("SLS", mech, [(None, None)] * mech.frames, None, strict,
                                  progress, clock.perf_counter())

    def eals(self, time, q, qdot, qddot, tendon_forces: TendonForces,
             epsilon: float | None = None, *, per_frame: bool = False, strict: bool = True,
             progress: Callable[[int, int], None] | None = None) -> LoadSharingResult:
        """EMG-assisted load sharing (SPEC §2, Eq 6.6). epsilon None: the smallest ε that keeps
        every frame feasible (per_frame: each frame's own smallest ε); frames infeasible even at
        EPSILON_MAX are solved with it and named in the status."""
        start = clock.perf_counter()
        if epsilon is not None and not (np.isfinite(epsilon) and epsilon >= 0):
            raise InvalidParameterError(f"epsilon must be a number ≥ 0, got {epsilon!r}")
        mech = self.mechanics(time, q, qdot, qddot)
        n = mech.frames
        columns, forces = self._emg_columns(tendon_forces, n)
        if epsilon is not None:
            frame_epsilon = np.full(n, float(epsilon))
        elif not columns.size:
            frame_epsilon = np.zeros(n)  # no EMG: EALS is SLS
        else:
            frame_epsilon = self.minimal_epsilon(mech, tendon_forces)
            if not per_frame:
                frame_epsilon[:] = np.nanmax(frame_epsilon, initial=0.0)
            frame_epsilon = np.nan_to_num(frame_epsilon, nan=EPSILON_MAX)
        bounds = [self._string_bounds(columns, forces[i], frame_epsilon[i], mech.strength[i])
                  for i in range(n)]
        reported = frame_epsilon if per_frame and epsilon is None else float(frame_epsilon[0])
        return self._solve_motion("EALS", mech, bounds, reported, strict, progress, start)

    def _solve_motion(self, method: str, mech: MotionMechanics, bounds: list, epsilon,
                      strict: bool, progress, start: float) -> LoadSharingResult:
        n, strings = mech.frames, len(self.string_names)
        solver = self._solver(warm_start=True)
        x = np.empty((n, self.hessian.size))
        jrf, residual, status = np.empty((n, 3)), np.empty(n), []
        active: ActiveSet | None = None
        for i in range(n):
            p = self.frame_qp(mech, i, *bounds[i])
            known = (p.certified(active, self.active_set_updates)
                     if active is not None and self.active_set_updates else None)
            x[i], reason = (known, "solved") if known is not None else self._solve_frame(solver, p)
            active = p.active_set(x[i]) if reason == "solved" else None
            status.append(reason)
            jrf[i] = p.jrf_matrix @ x[i] + p.jrf_offset
            residual[i] = p.equilibrium_residual(x[i])
            if progress is not None:
                progress(i + 1, n)
        jrf_glenoid = np.einsum("nji,nj->ni", mech.glenoid_axes, jrf)
        where = glenoid_intersection(self.model, jrf_glenoid)
        d = mech.dynamics
        gl = self.model.glenoid
        stops = strings + 2 + self.stop_directions.shape[1]
        result = LoadSharingResult(
            method, d.time, d.q, d.qdot, d.qddot, self.string_names, x[:, :strings],
            x[:, strings:strings + 2], x[:, strings + 2:stops],
            d.passive_torques + x[:, strings + 2:stops] @ self.stop_directions.T,
            tuple(stop.coordinate for stop in self.model.joint_stops),
            x[:, stops:] if self.reserves else np.zeros((n, len(COORDINATES))),
            jrf, jrf_glenoid, where.foci, where.stability_ratio, d.humerothoracic_elevation,
            residual, tuple(status), epsilon, (clock.perf_counter() - start) / n,
            self.body_weight, d.hand_load_kg,
            (gl.radius_inferior_superior, gl.radius_posterior_anterior))
        if strict and result.failures:
            listed = "; ".join(f"frame {i} (t = {t:g} s): {r}" for i, t, r in result.failures[:5])
            hint = ("reserves=True lets the motion finish; "
                    if reserves_can_help(result.failures, self.reserves) else "")
            error = SolverError(f"{method} failed at {len(result.failures)} of {n} frames: "
                                f"{listed}{' ...' if len(result.failures) > 5 else ''} "
                                f"({hint}strict=False returns the partial result)")
            error.result = result  # the partial result is not lost
            raise error
        return result

    def sensitivity(self, result: LoadSharingResult, tendon_forces: TendonForces,
                    delta: np.ndarray) -> Sensitivity:
        """First-order change of an EALS `result` (from this LoadSharing and these tendon
        forces) for tendon forces F_T + delta (n, m) [N], e.g. F_T(u ± σ_EMG) - F_T(u) (SPEC §2,
        Eq 4.8, at each frame's active set): an EMG string on its bound moves with it,
        (1 ∓ ε) ΔF_T; the free variables follow the KKT system."""
        mech = self.mechanics(result.time, result.q, result.qdot, result.qddot)
        columns, forces = self._emg_columns(tendon_forces, mech.frames)
        delta = np.asarray(delta, float)
        if delta.shape != forces.shape:
            raise InvalidParameterError(f"delta has shape {delta.shape}; expected {forces.shape} "
                                        "like the tendon forces")
        epsilon = np.broadcast_to(0.0 if result.epsilon is None else result.epsilon, mech.frames)
        strings = len(self.string_names)
        df, djrf = np.full((mech.frames, strings), np.nan), np.full((mech.frames, 3), np.nan)
        for i in np.flatnonzero(np.array(result.status) == "solved"):
            p = self.frame_qp(mech, i, *self._string_bounds(columns, forces[i], epsilon[i],
                                                            mech.strength[i]))
            x = np.concatenate([result.forces[i], result.multipliers[i],
                                result.stop_reactions[i],
                                result.reserves[i] if self.reserves else []])
            active = p.active_set(x)
            moved = np.zeros_like(x)
            lower_moves = (1.0 - epsilon[i]) * delta[i] * (p.lower[columns] > 0.0)
            moved[columns] = np.where(active.on_lower[columns], lower_moves,
                                      (1.0 + epsilon[i]) * delta[i])
            rows = len(COORDINATES) + int(active.on_facet.sum())
            step = p.kkt_step(active, moved, np.zeros(rows))
            df[i], djrf[i] = step[:strings], p.jrf_matrix @ step
        with np.errstate(invalid="ignore", divide="ignore"):
            djrf_norm = np.einsum("ni,ni->n", result.joint_reaction, djrf) / result.jrf
        return Sensitivity(df, djrf, djrf_norm)


def reserves_can_help(failures: Sequence[tuple[int, float, str]], reserves: bool) -> bool:
    """Whether reserve torques would let failed frames solve: only frames that are infeasible
    (muscles or cone), and only when the reserves are not already on."""
    return not reserves and any(reason.startswith("infeasible") for _, _, reason in failures)


def check_excitations(time: np.ndarray, excitations: Mapping[str, np.ndarray]) -> None:
    """Raise naming the muscle group and time [s] of the first excitation that is not finite
    or outside [0, 1]."""
    for g, u in excitations.items():
        u = np.asarray(u, float)
        bad = np.flatnonzero(~(np.isfinite(u) & (u >= 0.0) & (u <= 1.0)))
        if bad.size:
            raise InvalidParameterError(f"excitation of {g} is {u[bad[0]]} at time "
                                        f"{time[bad[0]]:g} s; it must be finite and in [0, 1]")


def string_lengths(paths: MusclePaths, q: np.ndarray) -> np.ndarray:
    """Musculotendon lengths l_MT (n, n_strings) [m] of every string along postures q (n, 11)."""
    return np.array([paths.lengths(posture) for posture in np.asarray(q, float)])


def emg_tendon_forces(model: ShoulderModel, time: np.ndarray, string_names: Sequence[str],
                      lengths: np.ndarray, excitations: Mapping[str, np.ndarray],
                      **hill_options) -> TendonForces:
    """Tendon forces F_T [N] of the strings of the muscles with EMG (SPEC §2, Eq 6.6): the Hill
    model (SPEC §5) of each string driven by its group's excitation u(t) in [0, 1] (n,) and its
    length l_MT(t) from `lengths` (n, len(string_names)) [m], e.g. `string_lengths`. A string
    has its group's parameters and a 1/n share of F_O; hill_options go to `HillMuscle`."""
    time = np.asarray(time, float)
    lengths = np.asarray(lengths, float)
    if lengths.shape != (time.size, len(string_names)):
        raise InvalidParameterError(f"lengths have shape {lengths.shape}; expected "
                                    f"({time.size}, {len(string_names)}): one row per time "
                                    "sample, one column per string")
    unknown = [g for g in excitations if g not in model.muscles]
    if unknown:
        raise InvalidParameterError(f"EMG of unknown muscle(s) {', '.join(unknown)}; known: "
                                    + ", ".join(model.muscles))
    strings = [s for s in string_names if group_of(s) in excitations]
    missing = [g for g in excitations if all(group_of(s) != g for s in strings)]
    if missing:
        raise InvalidParameterError(f"no strings of {', '.join(missing)} among the string names")
    for g, u in excitations.items():
        if np.shape(u) != time.shape:
            raise InvalidParameterError(f"excitation of {g} has shape {np.shape(u)}; expected "
                                        f"{time.shape}, one value per time sample")
    check_excitations(time, excitations)
    groups = [model.muscles[group_of(s)] for s in strings]
    share = [sum(group_of(t) == g.name for t in string_names) for g in groups]
    muscle = HillMuscle(
        [g.max_isometric_force / n for g, n in zip(groups, share)],
        [g.optimal_fiber_length for g in groups], [g.max_contraction_velocity for g in groups],
        [g.tendon_slack_length for g in groups], [g.pennation_at_optimal for g in groups],
        **hill_options)
    excitation = np.column_stack([np.asarray(excitations[g.name], float) for g in groups])
    columns = [list(string_names).index(s) for s in strings]
    simulation = muscle.simulate(time, excitation, lengths[:, columns])
    return TendonForces(tuple(strings), simulation.tendon_force.reshape(time.size, len(strings)))


# --- figures ---------------------------------------------------------------------------------


def _title(result: LoadSharingResult) -> str:
    load = f", {result.hand_load_kg:g} kg in hand" if result.hand_load_kg else ""
    epsilon = "" if not isinstance(result.epsilon, float) else f", ε = {result.epsilon:.3g}"
    return f"{result.method}{epsilon}{load}"


def _plot_jrf(result: LoadSharingResult, path: Path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(np.degrees(result.elevation), result.jrf, "k", lw=2)
    ax.set_xlabel("humerothoracic elevation [deg]")
    ax.set_ylabel("GH joint reaction force [N]")
    weight = result.body_weight
    ax.secondary_yaxis("right", functions=(lambda f: 100 * f / weight,
                                           lambda p: p * weight / 100)).set_ylabel("[% BW]")
    ax.set_title(f"GH joint reaction, {_title(result)}")
    ax.grid(alpha=0.3)
    return save_figure(fig, path)


FORCE_SHOWN = 1.0  # [N]: groups whose peak force stays below are listed, not drawn
MUSCLE_REGIONS = (  # one panel each in group_forces.png
    ("scapulothoracic", ("subclavius", "serratus", "trapezius", "levator", "rhomboid",
                         "pectoralis_minor")),
    ("thoracohumeral", ("pectoralis_major", "latissimus")),
    ("deltoid and rotator cuff", ("deltoid", "supraspinatus", "infraspinatus", "subscapularis",
                                  "teres", "coracobrachialis")),
    ("elbow and forearm", ("triceps", "biceps", "brachialis", "brachioradialis", "supinator",
                           "pronator", "flexor", "extensor")),
)


def _plot_group_forces(result: LoadSharingResult, path: Path) -> Path:
    """Group forces [N] of the groups that carry force, one panel per region, one shared scale;
    the others named below the panels."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), sharex=True, sharey=True)
    deg = np.degrees(result.elevation)
    peaks = np.nanmax(np.nan_to_num(result.group_forces, nan=0.0), axis=0, initial=0.0)
    for ax, (region, prefixes) in zip(axes.flat, MUSCLE_REGIONS):
        for k, name in enumerate(result.groups):
            if name.startswith(prefixes) and peaks[k] >= FORCE_SHOWN:
                ax.plot(deg, result.group_forces[:, k], lw=1.4, label=name.replace("_", " "))
        ax.set_title(region)
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=7, ncol=2, loc="upper left")
    for ax in axes[1]:
        ax.set_xlabel("humerothoracic elevation [deg]")
    for ax in axes[:, 0]:
        ax.set_ylabel("muscle group force [N]")
    idle = [n.replace("_", " ") for n, p in zip(result.groups, peaks) if p < FORCE_SHOWN]
    if idle:
        fig.text(0.01, 0.005, f"peak < {FORCE_SHOWN:g} N, not drawn: " + ", ".join(idle),
                 fontsize=7, wrap=True)
    fig.suptitle(f"Muscle group forces, {_title(result)}")
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.14, top=0.91, wspace=0.05, hspace=0.15)
    return save_figure(fig, path, tight=False)


def _plot_stability(result: LoadSharingResult, path: Path) -> Path:
    plt = pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    deg = np.degrees(result.elevation)
    left.plot(deg, result.stability_ratio, "k", lw=2)
    left.set_xlabel("humerothoracic elevation [deg]")
    left.set_ylabel("stability ratio SR (Eq 6.7)")
    left.set_ylim(-0.05, 1.05)
    left.grid(alpha=0.3)
    a_is, a_pa = result.fossa_radii
    angle = np.linspace(0, 2 * np.pi, 200)
    right.plot(1e3 * a_pa * np.sin(angle), 1e3 * a_is * np.cos(angle), "b", label="fossa ellipse")
    dots = right.scatter(1e3 * result.foci[:, 1], 1e3 * result.foci[:, 0], c=deg, s=12,
                         cmap="viridis")
    pressed = np.flatnonzero(np.isfinite(result.foci[:, 0]))
    if pressed.size:  # start and end, as in the thesis's Fig 6.6
        for index, marker, label in ((pressed[0], "x", "start"), (pressed[-1], "o", "end")):
            right.plot(1e3 * result.foci[index, 1], 1e3 * result.foci[index, 0], marker,
                       color="r", ms=8, mfc="none", label=label)
    fig.colorbar(dots, ax=right, label="elevation [deg]")
    right.set_xlabel("posterior → anterior [mm]")
    right.set_ylabel("inferior → superior [mm]")
    right.set_title("glenoid seen from lateral; dots: where the JRF line crosses the glenoid "
                    "plane", fontsize=9)
    left.set_title("SR = 1 - (d_IS/a_IS)² - (d_PA/a_PA)²: 1 centred, 0 on the rim", fontsize=9)
    right.set_aspect("equal")
    right.grid(alpha=0.3)
    right.legend(fontsize=8, loc="upper right")
    fig.suptitle(f"JRF intersection foci on the glenoid, {_title(result)}")
    return save_figure(fig, path)
