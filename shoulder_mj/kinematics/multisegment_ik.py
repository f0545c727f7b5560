"""Multi-segment optimisation (SPEC §4, Eq 4.6) and its first-order sensitivity (Eq 4.8–4.9).

Per frame: min_q Σ_j w_j |x_j(q) - m_j|² subject to Φ_TS(q) = Φ_AI(q) = 0, with the measured
landmarks m_j in the thorax frame. Solver: Gauss–Newton steps on the KKT system of the
linearised problem, Levenberg–Marquardt damping (a step is kept only if it lowers the cost),
each trial point projected back onto Φ = 0 by Newton's method; analytic Jacobians from
Pinocchio frame Jacobians of the landmark frames; each frame warm-started from the previous one
(the first from rest, as in the thesis). The GH Z-Y-Z angles are reported on the branch where
gh_elevation is mostly positive (``gh_branch``).

Identifiability: the clavicle carries only SC and AC, both on its long axis, so turning the
clavicle about that axis while the acromioclavicular angles undo it moves no landmark:
``sc_axial_rotation`` is prescribed (0 by default, which is what the thesis's optimisation
returned; or given per frame, e.g. from the rhythm). At gh_elevation = 0 only the sum of the
GH plane and axial angles is defined; the damping keeps the split at the warm start's.

Markers come in the laboratory frame: each frame's thorax pose is the least-squares rigid fit
(Kabsch) of the thorax markers (IJ, PX, C7, T8 or weighted combinations of them, at least three
non-collinear points) onto the model's, and every marker is carried into the thorax frame with
it. A marker may be a weighted combination of landmarks (``markers.MarkerMapping``): the model
matches the same combination of its landmarks to it.

Robustness (never abort a trial): coordinates stay inside their ranges (bounds, projected
Gauss–Newton: a coordinate at a bound that the gradient pushes outwards is held for the step);
a frame that does not converge keeps its best feasible iterate and is flagged
(``IKResult.converged``); coordinates no marker sees (no epicondyle or forearm marker) are
held at a stated posture; an optional prior pulls the girdle towards the rhythm.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numba import njit

from shoulder_mj.errors import InputFileError, InvalidParameterError, SolverError
from shoulder_mj.kinematics.motion import Motion, smooth_motion
from shoulder_mj.io.markers import (MarkerTrajectories, marker_definitions)
from shoulder_mj.names import COORDINATES, LANDMARKS, THORAX_LANDMARKS
from shoulder_mj.model.definition import Ellipsoid
from shoulder_mj.model.skeleton import Skeleton, least_norm, minimum_norm_step

IK_LANDMARKS: tuple[str, ...] = ("SC", "AC", "AA", "TS", "AI", "GH", "EM", "EL", "US", "RS")
"""The moving landmarks of Eq 4.6 (HU, the epicondyles' midpoint, adds nothing)."""

ESTIMATED_LANDMARKS: tuple[str, ...] = ("GH", "TS", "AI")
DEFAULT_PRESCRIBED: tuple[str, ...] = ("sc_axial_rotation",)
CONSTRAINT_TOLERANCE = 1e-10
"""|Φ| at every reconstructed frame (the issue asks for 1e-8)."""
COST_TOLERANCE = 1e-5
"""Default ``cost_tolerance``: a frame has converged when an accepted step lowers the cost by
less than this fraction (near the optimum the markers are then within about
sqrt(1e-5) = 0.3 % of their rms residual of it), or moves no marker by more than the
displacement tolerance."""

SEEN_BY: dict[str, tuple[str, ...]] = {
    "gh_plane_of_elevation": ("EM", "EL", "HU", "US", "RS"),
    "gh_elevation": ("EM", "EL", "HU", "US", "RS"),
    "gh_axial_rotation": ("EM", "EL", "HU", "US", "RS"),
    "elbow_flexion": ("US", "RS"),
    "forearm_pronation": ("RS",),
}
"""Coordinates and the landmarks that see them: without a marker on one of these, the
coordinate is held (at ``reconstruct``'s ``hold`` value, default 0 = the model's rest)."""

UNBOUNDED: tuple[str, ...] = ("gh_plane_of_elevation", "gh_elevation", "gh_axial_rotation")
"""Coordinates not bounded during the solve: the GH Z-Y-Z angles have two branches, (p, e, a)
and (p + π, -e, a + π), chosen for the whole trial afterwards (``gh_branch``), and at zero
elevation only p + a is defined; values outside their ranges are reported by
``reconstruction_warnings``."""

THORAX_RESIDUAL_WARNING = 0.010
"""[m] thorax markers farther than this from the rigid fit are reported."""
MARKER_RESIDUAL_WARNING = 0.020
"""[m] markers farther than this from the model after the fit are reported."""
BOUND_TOLERANCE = 1e-6
"""[rad] a coordinate this close to a bound of its range is reported as at the bound."""

GH_INDICES = np.array([COORDINATES.index(c) for c in
                ("gh_plane_of_elevation", "gh_elevation", "gh_axial_rotation")])


@dataclass(frozen=True, eq=False)
class IKResult:
    """Reconstructed coordinates: time (n,) [s]; q (n, 11) [rad]; residuals (n, k) [m]: the
    distance of each marker of ``markers`` (landmark codes or combination labels) to its
    model point; iterations (n,); constraint (n,) max |Φ|; ``prescribed``: coordinates that
    were held, not solved; converged (n,): False where a frame stopped at the iteration limit
    (it keeps its best feasible iterate)."""

    time: np.ndarray
    q: np.ndarray
    markers: tuple[str, ...]
    residuals: np.ndarray
    iterations: np.ndarray
    constraint: np.ndarray
    prescribed: tuple[str, ...]
    converged: np.ndarray

    def motion(self, skeleton: Skeleton, cutoff: float | None = None,
               derivative_cutoff: float | None = None) -> Motion:
        """The motion with q smoothed and differentiated by ``kinematics.smooth_motion``
        (``cutoff`` [Hz] of q, default its DEFAULT_CUTOFF, and ``derivative_cutoff`` of q̇, q̈,
        default the lower of it and DERIVATIVE_CUTOFF; 0 = no smoothing)."""
        return smooth_motion(skeleton, self.time, self.q, cutoff, derivative_cutoff)


class MultiSegmentIK:
    """Eq 4.6 for one set of markers (landmarks or weighted combinations of them); ``weights``
    per marker (default 1), ``prescribed`` coordinates held at given values, the others inside
    their ranges (except UNBOUNDED). Iterations stop when a step moves no marker by more than
    ``displacement_tolerance`` [m] (so a direction no marker sees cannot hold them up) or lowers
    the cost by less than ``cost_tolerance`` of it; after ``max_iterations`` the frame keeps its
    best feasible iterate and is flagged."""

    def __init__(self, skeleton: Skeleton,
                 markers: Sequence[str] | Mapping[str, Mapping[str, float]],
                 weights: Mapping[str, float] | None = None,
                 prescribed: Sequence[str] = DEFAULT_PRESCRIBED, *,
                 displacement_tolerance: float = 1e-8, max_iterations: int = 50,
                 cost_tolerance: float = COST_TOLERANCE, prior_weight: float = 0.0):
        """``markers``: landmark codes of IK_LANDMARKS, or marker name -> {landmark code:
        weight} (a weighted combination of landmarks); ``prior_weight`` [m²/rad²]: λ of the
        prior term λ |q - q_prior|² (``solve``'s ``prior``)."""
        if not isinstance(markers, Mapping):
            unknown = [c for c in markers if c not in IK_LANDMARKS]
            if unknown or not markers:
                raise InvalidParameterError(f"IK landmarks {', '.join(unknown) or '(none)'} not "
                                            f"usable; choose from {', '.join(IK_LANDMARKS)}")
            markers = {c: {c: 1.0} for c in markers}
        if not markers:
            raise InvalidParameterError("no markers to fit")
        codes = sorted({c for d in markers.values() for c in d}, key=LANDMARKS.index)
        if not set(codes) - set(THORAX_LANDMARKS):
            raise InvalidParameterError("no marker is on a moving segment")
        weights = dict(weights or {})
        for code, w in weights.items():
            if code not in (*IK_LANDMARKS, *THORAX_LANDMARKS, *markers):
                raise InvalidParameterError(f"weight for unknown marker {code!r}; known: "
                                            + ", ".join(dict.fromkeys((*markers, *IK_LANDMARKS))))
            if not (np.isfinite(w) and w >= 0):
                raise InvalidParameterError(f"weight of {code} must be >= 0, got {w}")
        if not (np.isfinite(prior_weight) and prior_weight >= 0):
            raise InvalidParameterError(f"prior weight must be >= 0, got {prior_weight}")
        for name in prescribed:
            if name not in COORDINATES:
                raise InvalidParameterError(f"unknown prescribed coordinate {name!r}; known: "
                                            + ", ".join(COORDINATES))
        self.skeleton = skeleton
        self.markers = tuple(markers)
        self._definitions, self._options = markers, dict(
            weights=weights, prescribed=prescribed, displacement_tolerance=displacement_tolerance,
            max_iterations=max_iterations, cost_tolerance=cost_tolerance,
            prior_weight=prior_weight)
        self.weights = np.array([float(weights.get(c, 1.0)) for c in self.markers])
        self.prescribed = tuple(prescribed)
        self.free = np.array([i for i, c in enumerate(COORDINATES) if c not in prescribed])
        self._held = np.array([COORDINATES.index(c) for c in prescribed], dtype=int)
        self.displacement_tolerance = displacement_tolerance
        self.max_iterations = max_iterations
        self.cost_tolerance = cost_tolerance
        self.prior_weight = float(prior_weight)
        self.lower = np.array([-np.inf if c.name in UNBOUNDED else c.range[0]
                               for c in skeleton.model.coordinates])
        self.upper = np.array([np.inf if c.name in UNBOUNDED else c.range[1]
                               for c in skeleton.model.coordinates])
        model = skeleton.pin_model
        self._k = len(self.markers)
        moving = [c for c in codes if c not in THORAX_LANDMARKS]
        self._combination = np.array([[markers[m].get(c, 0.0) for c in moving]
                                      for m in self.markers])  # (k, moving codes)
        self._fixed = np.array([sum(w * skeleton.model.landmarks[c] for c, w in
                                    markers[m].items() if c in THORAX_LANDMARKS) + np.zeros(3)
                                for m in self.markers])  # thorax part, constant (k, 3)
        frames = [model.frames[model.getFrameId(f"landmark_{c}")]
                  for c in (*moving, "TS", "AI")]
        self._joints = sorted({f.parentJoint for f in frames})  # the bodies that carry them
        self._body = np.array([self._joints.index(f.parentJoint) for f in frames])
        offsets = skeleton.model.marker_offsets  # the markers' points; TS, AI touch the ribcage
        self._local = np.array([f.placement.translation for f in frames])  # in their body
        self._local[:len(moving)] += [offsets.get(c, np.zeros(3)) for c in moving]
        columns = [model.joints[model.getJointId(c)].idx_v for c in COORDINATES]
        self._columns = np.array(columns)
        self._support = np.array([[model.joints[model.getJointId(c)].id in
                                   model.supports[f.parentJoint] for c in COORDINATES]
                                  for f in frames])  # (codes + 2, 11): which q move the point
        ellipsoids = (skeleton.model.ribcage_ts, skeleton.model.ribcage_ai)
        self._centres = np.array([e.center for e in ellipsoids])
        self._axes2 = np.array([e.semi_axes**2 for e in ellipsoids])
        self._w3 = np.repeat(self.weights, 3)
        self._no_rows = np.zeros((6, len(COORDINATES)))
        self._is_free = np.isin(np.arange(len(COORDINATES)), self.free)

    # -- evaluation -----------------------------------------------------------------------

    def _kinematics(self, q: np.ndarray, jacobians: bool
                    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Model positions (k + 2, 3) of the markers (their landmark combinations), then TS
        and AI; with ``jacobians`` also their Jacobians (3 (k + 2), 11) in COORDINATES order
        (``_jacobian``). One forward kinematics pass; the landmark points from the placements
        of the few bodies that carry them."""
        model, data = self.skeleton.pin_model, self.skeleton.pin_data
        pin.forwardKinematics(model, data, self.skeleton.to_pinocchio(q))
        bodies = np.array([data.oMi[j].homogeneous for j in self._joints])
        self._points, positions = _marker_points(bodies, self._body, self._local,
                                                 self._combination, self._fixed)
        return positions, (self._jacobian() if jacobians else None)

    def _jacobian(self) -> np.ndarray:
        """Jacobians (3 (k + 2), 11) of ``_kinematics``' positions at the posture of its last
        call: each point's velocity v_O + ω × x from the joints' world motion columns (the
        frame Jacobian of Pinocchio, LOCAL_WORLD_ALIGNED), kept for the joints that carry it."""
        model, data = self.skeleton.pin_model, self.skeleton.pin_data
        return _marker_jacobians(pin.computeJointJacobians(model, data), self._columns,
                                 self._points, self._support, self._combination)

    def _constraints(self, positions: np.ndarray, jac: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray | None]:
        """Φ (2,) and, given the Jacobians, ∂Φ/∂q (2, 11) from the TS and AI rows of
        ``_kinematics`` (SPEC §1, Eq 4.2)."""
        values, rows = _ellipsoid_constraints(positions[self._k:], self._centres, self._axes2,
                                              jac is not None,
                                              self._no_rows if jac is None else jac[-6:])
        return values, (rows if jac is not None else None)

    def _cost(self, positions: np.ndarray, targets: np.ndarray, q: np.ndarray,
              prior: np.ndarray | None) -> float:
        cost = float(self.weights @ np.sum((positions[:self._k] - targets) ** 2, axis=1))
        if prior is not None:
            cost += self.prior_weight * float(np.nansum((q - prior) ** 2))
        return cost

    def project(self, q: np.ndarray, where: str = "frame",
                moving: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """q moved onto Φ = 0 by minimum-norm Newton steps in the ``moving`` coordinates
        (default: the free ones) that are not at a bound, kept inside the bounds, and its
        ``_kinematics`` positions; SolverError when Φ = 0 is out of reach."""
        q = np.array(q, dtype=float)
        moving = self.free if moving is None else moving
        for _ in range(30):
            positions, _ = self._kinematics(q, False)
            phi, _ = self._constraints(positions)
            if abs(phi).max() < CONSTRAINT_TOLERANCE:
                return q, positions
            phi, rows = self._constraints(positions, self._jacobian())
            if not _newton_step(q, rows, phi, moving, self.lower, self.upper):
                inside = moving[(q[moving] > self.lower[moving])
                                & (q[moving] < self.upper[moving])]
                q[inside] -= minimum_norm_step(rows[:, inside], phi)
                q[inside] = np.clip(q[inside], self.lower[inside], self.upper[inside])
        raise SolverError(f"{where}: cannot put TS and AI back on the ribcage ellipsoids "
                          f"(|Φ| = {np.max(np.abs(phi)):.3g})")

    def cost(self, q: np.ndarray, targets: np.ndarray) -> float:
        """Σ_j w_j |x_j(q) - m_j|² [m²] (Eq 4.6) for targets (k, 3)."""
        return self._cost(self._kinematics(q, False)[0], targets, q, None)

    def linearised(self, q: np.ndarray, targets: np.ndarray,
                   ellipsoids: tuple[Ellipsoid, Ellipsoid] | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """At posture q for targets (k, 3): the residuals r = x(q) - m (3k,), A = ∂x/∂q
        (3k, 11), Φ (2,) and ∇Φ (2, 11); Φ on the TS and AI ``ellipsoids`` given (default the
        model's)."""
        positions, jac = self._kinematics(q, True)
        rows = 3 * self._k
        centres, axes2 = self._centres, self._axes2
        if ellipsoids is not None:
            centres = np.array([e.center for e in ellipsoids])
            axes2 = np.array([e.semi_axes**2 for e in ellipsoids])
        phi, cjac = _ellipsoid_constraints(positions[self._k:], centres, axes2, True,
                                           jac[-6:])
        return (positions[:self._k] - targets).ravel(), jac[:rows], phi, cjac

    def on(self, skeleton: Skeleton) -> MultiSegmentIK:
        """The same problem (markers, weights, held coordinates, tolerances) on another
        skeleton, e.g. a rescaled one."""
        return MultiSegmentIK(skeleton, self._definitions, **self._options)

    def optimum_change(self, q: np.ndarray, targets: np.ndarray,
                       changes: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
                       step: float = 1e-6) -> np.ndarray:
        """First-order change (3k, p) of the residuals r = x(q*) - m at the optimum q* of Eq 4.6
        (targets m (k, 3)) when p model parameters change: ``changes`` holds per parameter the
        derivatives of ``linearised``'s (r, A, Φ, ∇Φ) at fixed q. The optimum's move solves
        [[∇²L, ∇Φᵀ], [∇Φ, 0]] [Δq; Δν] = [-∂∇L/∂p; -∂Φ/∂p] in the coordinates that move at q*
        (free, not held at a bound), ∇L = AᵀW r + ∇Φᵀν with ν from stationarity and ∇²L its
        central difference in q (as ``sensitivity``); Δr + A Δq is returned."""
        r, a, phi, cjac = self.linearised(q, targets)
        zeros = np.zeros(len(COORDINATES))
        moving = _kkt_system(a, r, self._w3, cjac, phi, q, self.lower, self.upper,
                             self._is_free, zeros, zeros, 0.0)[2]
        w = self._w3[:, None]
        nu = -np.linalg.lstsq(cjac[:, moving].T, (a[:, moving] * w).T @ r, rcond=None)[0]

        def gradient(qq: np.ndarray) -> np.ndarray:
            rr, aa, _, cc = self.linearised(qq, targets)
            return ((aa * w).T @ rr + cc.T @ nu)[moving]

        n = moving.size
        hessian = np.empty((n, n))
        for u, i in enumerate(moving):
            dq = np.zeros(len(COORDINATES))
            dq[i] = step
            hessian[:, u] = (gradient(q + dq) - gradient(q - dq)) / (2 * step)
        kkt = np.block([[(hessian + hessian.T) / 2, cjac[:, moving].T],
                        [cjac[:, moving], np.zeros((2, 2))]])
        rhs = np.array([np.r_[((da * w).T @ r + (a * w).T @ dr + dc.T @ nu)[moving], dphi]
                        for dr, da, dphi, dc in changes]).T
        move = -np.linalg.lstsq(kkt, rhs, rcond=1e-12)[0][:n]
        return np.array([dr for dr, _, _, _ in changes]).T + a[:, moving] @ move

    # -- solving ----------------------------------------------------------------------------

    def solve_frame(self, targets: np.ndarray, guess: np.ndarray, where: str = "frame",
                    prior: np.ndarray | None = None) -> tuple[np.ndarray, int, bool]:
        """The optimum q (11,) inside the bounds for targets (k, 3) [m] in the thorax frame,
        from ``guess`` (whose prescribed coordinates are kept); the number of iterations; and
        whether it converged (if not, q is the best feasible iterate). ``prior`` (11,) [rad],
        NaN where none, adds prior_weight |q - prior|²."""
        guess = np.array(guess, dtype=float)
        guess[self.free] = np.clip(guess[self.free], self.lower[self.free],
                                   self.upper[self.free])
        try:
            q, positions = self.project(guess, where)
        except SolverError:  # a guess off the ribcage: start again from rest
            rest = np.zeros(len(COORDINATES))
            rest[self._held] = guess[self._held]
            q, positions = self.project(rest, where)
        cost = self._cost(positions, targets, q, prior)
        prior_mask = np.zeros(len(COORDINATES)) if prior is None \
            else self.prior_weight * np.isfinite(prior)
        prior_target = np.zeros(len(COORDINATES)) if prior is None else np.nan_to_num(prior)
        damping = 1e-9
        rows = 3 * self._k
        at_q = True  # Pinocchio's data holds the kinematics of q (project's last pass)
        for iteration in range(1, self.max_iterations + 1):
            if at_q:
                jac = self._jacobian()
            else:
                positions, jac = self._kinematics(q, True)
            phi, cjac = self._constraints(positions, jac)
            kkt, rhs, moving = _kkt_system(jac[:rows], (positions[:self._k] - targets).ravel(),
                                           self._w3, cjac, phi, q, self.lower, self.upper,
                                           self._is_free, prior_mask, prior_target, damping)
            n = moving.size
            a = jac[:rows, moving]
            try:
                step = np.linalg.solve(kkt, rhs)[:n]
            except np.linalg.LinAlgError:  # e.g. the constraint rows lost rank at a bound
                step = np.linalg.lstsq(kkt, rhs, rcond=None)[0][:n]
            trial = q.copy()
            trial[moving] = np.clip(q[moving] + step, self.lower[moving], self.upper[moving])
            try:
                trial, trial_positions = self.project(trial, where, moving)
                trial_cost = self._cost(trial_positions, targets, trial, prior)
            except SolverError:
                trial_cost = np.inf
            at_q = trial_cost <= cost * (1 + 1e-14)  # equal up to rounding: keep the step
            if at_q:
                moved = a @ (trial - q)[moving]
                stalled = cost - trial_cost <= self.cost_tolerance * cost
                q, cost, positions = trial, trial_cost, trial_positions
                damping = max(damping / 10, 1e-12)
                if np.max(np.abs(moved)) < self.displacement_tolerance or stalled:
                    return q, iteration, True
            else:
                damping *= 10
                if damping > 1e6 or np.max(np.abs(a @ step)) < self.displacement_tolerance:
                    return q, iteration, True  # no descent left below the cost's resolution
        return q, self.max_iterations, False

    def solve(self, time: np.ndarray, targets: np.ndarray, *,
              prescribed_values: np.ndarray | None = None, start: np.ndarray | None = None,
              prior: np.ndarray | None = None,
              progress: Callable[[int, int], None] | None = None) -> IKResult:
        """Reconstruct every frame of targets (n, k, 3) [m, thorax frame], each frame
        warm-started from the previous one (the first from ``start`` (11,), default rest), or
        each from its own row of ``start`` (n, 11) (e.g. a solve of nearby markers);
        ``prescribed_values`` (n, len(prescribed)) [rad], default 0; ``prior`` (n, 11) [rad],
        NaN where none (see solve_frame). Every frame is solved; frames that did not converge
        are marked in ``converged``."""
        time = np.asarray(time, dtype=float)
        targets = np.asarray(targets, dtype=float)
        n = time.size
        if targets.shape != (n, len(self.markers), 3):
            raise InvalidParameterError(f"targets of shape {targets.shape}; expected "
                                        f"({n}, {len(self.markers)}, 3) for "
                                        f"{', '.join(self.markers)}")
        if not np.all(np.isfinite(targets)):
            frame, j = np.argwhere(~np.isfinite(targets).all(axis=2))[0]
            raise InvalidParameterError(f"target {self.markers[j]} is missing at frame "
                                        f"{frame}: fill the gaps first")
        held = np.zeros((n, self._held.size)) if prescribed_values is None \
            else np.asarray(prescribed_values, dtype=float).reshape(n, self._held.size)
        q = np.zeros((n, len(COORDINATES)))
        iterations = np.zeros(n, dtype=int)
        converged = np.zeros(n, dtype=bool)
        starts = None if start is None or np.ndim(start) == 1 else np.array(start, dtype=float)
        guess = np.zeros(len(COORDINATES)) if start is None or starts is not None \
            else np.array(start, dtype=float)
        for i in range(n):
            if starts is not None:
                guess = starts[i].copy()
            guess[self._held] = held[i]
            q[i], iterations[i], converged[i] = self.solve_frame(
                targets[i], guess, f"frame {i} (t = {time[i]:.4g} s)",
                None if prior is None else prior[i])
            guess = q[i].copy()
            if progress is not None:
                progress(i + 1, n)
        q[:, GH_INDICES] = gh_branch(q[:, GH_INDICES])
        positions = [self._kinematics(qi, False)[0] for qi in q]
        residuals = np.array([np.linalg.norm(p[:self._k] - t, axis=1)
                              for p, t in zip(positions, targets)])
        constraint = np.array([np.max(np.abs(self._constraints(p)[0])) for p in positions])
        return IKResult(time, q, self.markers, residuals, iterations, constraint,
                        self.prescribed, converged)

    # -- sensitivity ------------------------------------------------------------------------

    def sensitivity(self, q: np.ndarray, targets: np.ndarray, step: float = 1e-6) -> np.ndarray:
        """dq*/dm (11, 3k) [rad/m] at the optimum q* for targets m (Eq 4.8–4.9): the free rows
        of M⁻¹N with M = [[∇²L, ∇Φᵀ], [∇Φ, 0]], N = [-∂∇L/∂m; 0] = [2 AᵀW; 0]. ∇²L is the
        central difference of the analytic ∇L = 2 AᵀW (x(q) - m) + ∇Φᵀ ν (ν from stationarity);
        where M is singular (unidentifiable directions) the minimum-norm solution is used."""
        n, rows = self.free.size, 3 * self._k

        def gradient(qq: np.ndarray, nu: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
            positions, jac = self._kinematics(qq, True)
            objective = 2.0 * (jac[:rows, self.free] * self._w3[:, None]).T \
                @ (positions[:self._k] - targets).ravel()
            cjac = self._constraints(positions, jac)[1][:, self.free]
            if nu is None:
                nu = -np.linalg.lstsq(cjac.T, objective, rcond=None)[0]
            return objective + cjac.T @ nu, nu

        _, nu = gradient(q, None)
        hessian = np.empty((n, n))
        for k, i in enumerate(self.free):
            dq = np.zeros(len(COORDINATES))
            dq[i] = step
            hessian[:, k] = (gradient(q + dq, nu)[0] - gradient(q - dq, nu)[0]) / (2 * step)
        hessian = (hessian + hessian.T) / 2
        positions, jac = self._kinematics(q, True)
        cjac = self._constraints(positions, jac)[1][:, self.free]
        kkt = np.block([[hessian, cjac.T], [cjac, np.zeros((2, 2))]])
        data = np.vstack([2.0 * (jac[:rows, self.free] * self._w3[:, None]).T,
                          np.zeros((2, rows))])
        out = np.zeros((len(COORDINATES), rows))
        out[self.free] = np.linalg.lstsq(kkt, data, rcond=1e-10)[0][:n]
        return out

    def bands(self, result: IKResult, targets: np.ndarray, sigma: float) -> np.ndarray:
        """±1σ coordinate bands (n, 11) [rad] for independent perturbations of every target
        coordinate with standard deviation ``sigma`` [m] (first order, Eq 4.8)."""
        if not (np.isfinite(sigma) and sigma > 0):
            raise InvalidParameterError(f"sensitivity sigma must be positive, got {sigma} m")
        return np.array([sigma * np.sqrt(np.sum(self.sensitivity(q, t) ** 2, axis=1))
                         for q, t in zip(result.q, targets)])


def gh_branch(angles: np.ndarray) -> np.ndarray:
    """GH (plane, elevation, axial) trajectories (n, 3) [rad] on the branch with mostly
    positive elevation: (p + π, -e, a + π) is the same humerus orientation, so a trajectory
    solved on the negative side is turned over as a whole (frames stay continuous); plane and
    axial unwrapped, centred in (-π, π]."""
    plane, elevation, axial = np.array(angles, dtype=float).T
    if np.median(elevation) < 0:
        plane, elevation, axial = plane + np.pi, -elevation, axial + np.pi
    plane, axial = (np.unwrap(x) for x in (plane, axial))
    plane, axial = (x - 2 * np.pi * np.round(np.median(x) / (2 * np.pi)) for x in (plane, axial))
    return np.column_stack([plane, elevation, axial])


# -- marker preparation -----------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ThoraxPose:
    """Per frame x_thorax = rotation @ x_lab + translation: rotation (n, 3, 3), translation
    (n, 3) [m]; residuals (n, k) [m] of the thorax markers ``markers`` after the fit."""

    rotation: np.ndarray
    translation: np.ndarray
    markers: tuple[str, ...]
    residuals: np.ndarray

    def to_thorax(self, positions: np.ndarray) -> np.ndarray:
        """Lab positions (n, m, 3) → thorax frame."""
        return np.einsum("nij,nmj->nmi", self.rotation, positions) + self.translation[:, None]

    def to_lab(self, positions: np.ndarray) -> np.ndarray:
        """Thorax-frame positions (n, m, 3) → lab frame."""
        return np.einsum("nji,nmj->nmi", self.rotation, positions - self.translation[:, None])


def thorax_pose(markers: MarkerTrajectories, skeleton: Skeleton,
                definitions: Mapping[str, Mapping[str, float]] | None = None) -> ThoraxPose:
    """Least-squares rigid fit (Kabsch) of the measured thorax markers onto the model's, per
    frame. Thorax markers: those whose ``definitions`` (default: marker names that are landmark
    codes) use IJ, PX, C7, T8 only; at least three non-collinear ones are needed."""
    definitions = marker_definitions(markers.names) if definitions is None else definitions
    present = tuple(m for m, d in definitions.items()
                    if m in markers.names and set(d) <= set(THORAX_LANDMARKS))
    model = np.array([sum(w * skeleton.model.landmarks[c] for c, w in definitions[m].items())
                      for m in present]).reshape(-1, 3)
    if len(present) < 3 or np.linalg.svd(model - model.mean(axis=0), compute_uv=False)[1] \
            < 0.01:  # the points span less than a centimetre across a line
        raise InputFileError(f"the thorax pose needs at least 3 non-collinear thorax markers "
                             f"({', '.join(THORAX_LANDMARKS)} or weighted combinations of "
                             f"them); the markers have {', '.join(present) or 'none'}")
    measured = markers.subset(present).positions
    m_mean, p_mean = measured.mean(axis=1), model.mean(axis=0)
    cov = np.einsum("nki,kj->nij", measured - m_mean[:, None], model - p_mean)
    u, _, vt = np.linalg.svd(cov)
    sign = np.sign(np.linalg.det(np.einsum("nij,njk->nik", u, vt)))
    fix = np.broadcast_to(np.eye(3), u.shape).copy()
    fix[:, 2, 2] = sign
    rotation = np.einsum("nji,njk,nlk->nil", vt, fix, u)  # V diag(1, 1, d) Uᵀ
    translation = p_mean - np.einsum("nij,nj->ni", rotation, m_mean)
    fitted = np.einsum("nij,nkj->nki", rotation, measured) + translation[:, None]
    return ThoraxPose(rotation, translation, present, np.linalg.norm(fitted - model, axis=2))


def humerothoracic_elevation(landmarks: Mapping[str, np.ndarray], skeleton: Skeleton
                             ) -> np.ndarray:
    """Angle [rad] between the humerus long axis (HU→GH, HU the epicondyles' midpoint) and its
    rest direction, thorax frame: the elevation the rhythm is indexed by. ``landmarks``: code ->
    (n, 3) trajectories with GH, EM, EL (e.g. ``PreparedMarkers.landmarks``)."""
    missing = [c for c in ("GH", "EM", "EL") if c not in landmarks]
    if missing:
        raise InputFileError(f"the humerothoracic elevation (for the rhythm) needs GH, EM, EL; "
                             f"the markers do not give {', '.join(missing)}")
    lm = skeleton.model.landmarks
    rest = lm["GH"] - (lm["EM"] + lm["EL"]) / 2
    axis = landmarks["GH"] - (landmarks["EM"] + landmarks["EL"]) / 2
    cosine = axis @ rest / (np.linalg.norm(axis, axis=1) * np.linalg.norm(rest))
    return np.arccos(np.clip(cosine, -1.0, 1.0))


# -- compiled kernels of the evaluation (numba: the per-iteration arithmetic between Pinocchio's
# kinematics passes, which numpy would spend in call overhead on these small arrays) ---------


@njit(cache=True)
def _marker_points(bodies: np.ndarray, body: np.ndarray, local: np.ndarray,
                   combination: np.ndarray, fixed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Landmark points x = R p + t (points, 3) from their bodies' placements (bodies, 4, 4)
    and local positions p; the marker positions: combinations of all but the last two points
    plus their thorax part ``fixed``, then the last two (TS, AI)."""
    n, k = body.size, combination.shape[0]
    points = np.empty((n, 3))
    for f in range(n):
        b = bodies[body[f]]
        for i in range(3):
            points[f, i] = (b[i, 0] * local[f, 0] + b[i, 1] * local[f, 1]
                            + b[i, 2] * local[f, 2]) + b[i, 3]
    positions = np.empty((k + 2, 3))
    for m in range(k):
        for i in range(3):
            total = 0.0
            for c in range(n - 2):
                total += combination[m, c] * points[c, i]
            positions[m, i] = total + fixed[m, i]
    positions[k:] = points[n - 2:]
    return points, positions


@njit(cache=True)
def _marker_jacobians(world: np.ndarray, columns: np.ndarray, points: np.ndarray,
                      support: np.ndarray, combination: np.ndarray) -> np.ndarray:
    """∂x/∂q (3 (k + 2), len(columns)) of ``_marker_points``' positions: per point and joint
    column of the world Jacobian (6, nv) (v_O; ω), v_O + ω × x where the joint carries the
    point (``support``), zero elsewhere."""
    n, m, k = points.shape[0], columns.size, combination.shape[0]
    jac = np.zeros((n, 3, m))
    for f in range(n):
        x0, x1, x2 = points[f, 0], points[f, 1], points[f, 2]
        for c in range(m):
            if support[f, c]:
                j = columns[c]
                w0, w1, w2 = world[3, j], world[4, j], world[5, j]
                jac[f, 0, c] = world[0, j] + (w1 * x2 - w2 * x1)
                jac[f, 1, c] = world[1, j] + (w2 * x0 - w0 * x2)
                jac[f, 2, c] = world[2, j] + (w0 * x1 - w1 * x0)
    out = np.empty((3 * (k + 2), m))
    for r in range(k):
        for i in range(3):
            for c in range(m):
                total = 0.0
                for p in range(n - 2):
                    total += combination[r, p] * jac[p, i, c]
                out[3 * r + i, c] = total
    for t in range(2):
        out[3 * (k + t):3 * (k + t) + 3] = jac[n - 2 + t]
    return out


@njit(cache=True)
def _ellipsoid_constraints(points: np.ndarray, centres: np.ndarray, axes2: np.ndarray,
                           with_rows: bool, jac: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Φ_i = Σ (x - c)² / a² - 1 of points (2, 3) on their ellipsoids (centres, squared
    semi-axes (2, 3)) and, ``with_rows``, ∂Φ/∂q (2, nv) = 2 ((x - c) / a²) ∂x/∂q from the
    points' Jacobian rows jac (6, nv)."""
    values = np.empty(2)
    rows = np.zeros((2, jac.shape[1]))
    for i in range(2):
        total = 0.0
        for a in range(3):
            offset = points[i, a] - centres[i, a]
            scaled = offset / axes2[i, a]
            total += scaled * offset
            if with_rows:
                rows[i] += 2.0 * scaled * jac[3 * i + a]
        values[i] = total - 1.0
    return values, rows


@njit(cache=True)
def _newton_step(q: np.ndarray, rows: np.ndarray, phi: np.ndarray, moving: np.ndarray,
                 lower: np.ndarray, upper: np.ndarray) -> bool:
    """One minimum-norm Newton step q -= rowsᵀ (rows rowsᵀ)⁻¹ Φ (``least_norm``) in the
    ``moving`` coordinates strictly inside their bounds, clipped to them, in place; False (q
    untouched) where the two rows are (nearly) parallel there (the caller's pseudo-inverse
    step, ``minimum_norm_step``)."""
    inside = np.array([i for i in moving if lower[i] < q[i] < upper[i]], dtype=np.int64)
    step, solved = least_norm(np.ascontiguousarray(rows[:, inside]), phi)
    if not solved:
        return False
    for u, i in enumerate(inside):
        q[i] = min(max(q[i] - step[u], lower[i]), upper[i])
    return True


@njit(cache=True)
def _kkt_system(jac: np.ndarray, residual: np.ndarray, w3: np.ndarray, cjac: np.ndarray,
                phi: np.ndarray, q: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                free: np.ndarray, prior_mask: np.ndarray, prior_target: np.ndarray,
                damping: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The damped Gauss-Newton KKT system [[AᵀWA + λ_p + μ I, ∇Φᵀ], [∇Φ, 0]] [Δq; ν] =
    [-g; -Φ] of Eq 4.6 linearised at q (A = jac (3k, 11), g = AᵀW r + λ_p (q - q_prior)) in
    the coordinates that move: free and not at a bound the gradient pushes them past; returns
    the matrix, the right-hand side and those coordinates."""
    m = q.size
    gradient = np.zeros(m)
    for j in range(m):
        total = 0.0
        for r in range(residual.size):
            total += jac[r, j] * w3[r] * residual[r]
        gradient[j] = total + prior_mask[j] * (q[j] - prior_target[j])
    moving = np.array([j for j in range(m) if free[j]
                       and not ((q[j] <= lower[j] and gradient[j] > 0)
                                or (q[j] >= upper[j] and gradient[j] < 0))], dtype=np.int64)
    n = moving.size
    kkt = np.zeros((n + 2, n + 2))
    rhs = np.empty(n + 2)
    for u in range(n):
        i = moving[u]
        for v in range(n):
            j = moving[v]
            total = 0.0
            for r in range(residual.size):
                total += jac[r, i] * (jac[r, j] * w3[r])
            kkt[u, v] = total
        kkt[u, u] += prior_mask[i]
        kkt[u, u] += damping
        for t in range(2):
            kkt[u, n + t] = kkt[n + t, u] = cjac[t, i]
        rhs[u] = -gradient[i]
    rhs[n:] = -phi
    return kkt, rhs, moving
