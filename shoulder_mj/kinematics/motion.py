"""Feasible motions of the constrained shoulder (SPEC §4, thesis ch. 4 and GUI option 1).

The 11 coordinates carry 9 degrees of freedom: the two scapulothoracic constraints
Φ_TS(q) = Φ_AI(q) = 0 (SPEC §1, Eq 4.2) fix two girdle coordinates once the other nine are
chosen. The dependent pair is ``DEPENDENT`` = (ac_tilt, ac_protraction): tilt about the
scapular spine swings AI onto or off the ribcage and protraction about the in-plane axis
swings the medial border (TS), so their 2 × 2 block of the constraint Jacobian stays well
conditioned (condition number 6 at rest, below 20 over the presets' 0–150° elevations), while
upward rotation mostly slides TS and AI along the surface.

Derivatives are exact, not finite differences of q: J q̇ = 0 and J q̈ = -J̇ q̇, where J̇ q̇ is
Φ̈ at q̈ = 0 from Pinocchio's classical accelerations of the TS and AI frames
(``constraint_bias``).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline

from shoulder_mj.choices import DEFAULT_CUTOFF, DERIVATIVE_CUTOFF
from shoulder_mj.errors import InputFileError, InvalidParameterError, SolverError
from shoulder_mj.io.markers import MarkerTrajectories
from shoulder_mj.model.definition import ShoulderModel
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.scaling import Scaling, skeleton_of
from shoulder_mj.model.skeleton import Skeleton, minimum_norm_step
from shoulder_mj.io.storage import Storage, in_radians, read_storage, write_storage
from shoulder_mj.io.textfiles import read_toml, toml_number

DEPENDENT: tuple[str, str] = ("ac_tilt", "ac_protraction")
"""The girdle coordinates solved from Φ_TS = Φ_AI = 0 in generated motions."""

INDEPENDENT: tuple[str, ...] = tuple(c for c in COORDINATES if c not in DEPENDENT)
"""The nine coordinates a generated motion prescribes, in COORDINATES order."""

SPEED_SUFFIX, ACCEL_SUFFIX = "_speed", "_accel"
CONSTRAINT_TOLERANCE = 1e-12
"""|Φ| reached by ``solve_dependent`` (Φ is dimensionless: 1e-12 is far below a nanometre)."""


PHI_TOLERANCE = 1e-5
"""Largest |Φ_TS|, |Φ_AI| of a motion accepted for analysis (`admissible_motion`): with
Φ = (p - c)ᵀ E (p - c) - 1, |Φ| ≈ 2 δ / a, i.e. a landmark about 0.5 µm off a 0.1 m ellipsoid."""


class RangeWarning(UserWarning):
    """A generated motion leaves a coordinate's range (the model data file's)."""


_DEP = np.array([COORDINATES.index(c) for c in DEPENDENT])
_IND = np.array([COORDINATES.index(c) for c in INDEPENDENT])
_GIRDLE_INDEPENDENT = INDEPENDENT[:4]  # sc_* and ac_upward_rotation
_CONSTRAINED = ("TS", "AI")


@dataclass(frozen=True, eq=False)
class Motion:
    """Coordinates over time: time (n,) [s]; q, qdot, qddot (n, 11) [rad, rad/s, rad/s²] in
    COORDINATES order; source: where it came from (a file or a preset), named by errors."""

    time: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray
    source: str = "motion"

    def __post_init__(self) -> None:
        time = np.array(self.time, dtype=float)
        if time.ndim != 1 or time.size < 1 or np.any(np.diff(time) <= 0):
            raise InvalidParameterError("motion time must be a 1-D strictly increasing array")
        for name in ("q", "qdot", "qddot"):
            values = np.array(getattr(self, name), dtype=float)
            if values.shape != (time.size, len(COORDINATES)):
                raise InvalidParameterError(f"motion {name} has shape {values.shape}; expected "
                                            f"({time.size}, {len(COORDINATES)})")
            values.setflags(write=False)
            object.__setattr__(self, name, values)
        time.setflags(write=False)
        object.__setattr__(self, "time", time)

    def coordinate(self, name: str) -> np.ndarray:
        """Values of coordinate ``name`` over time [rad]."""
        if name not in COORDINATES:
            raise InvalidParameterError(f"unknown coordinate {name!r}; known: "
                                        + ", ".join(COORDINATES))
        return self.q[:, COORDINATES.index(name)]


def quintic(time: np.ndarray, duration: float, start: np.ndarray, end: np.ndarray,
            start_velocity: np.ndarray, end_velocity: np.ndarray,
            start_acceleration: np.ndarray, end_acceleration: np.ndarray,
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic polynomials meeting position, velocity and acceleration at both ends.

    time (n,) in [0, duration]; boundary values (m,) per trajectory. Returns value, first and
    second time derivative, each (n, m).
    """
    T = float(duration)
    boundary = np.array([start, start_velocity, start_acceleration, end, end_velocity,
                         end_acceleration], dtype=float).reshape(6, -1)
    rows = np.array([[1, 0, 0, 0, 0, 0],
                     [0, 1, 0, 0, 0, 0],
                     [0, 0, 2, 0, 0, 0],
                     [1, T, T**2, T**3, T**4, T**5],
                     [0, 1, 2 * T, 3 * T**2, 4 * T**3, 5 * T**4],
                     [0, 0, 2, 6 * T, 12 * T**2, 20 * T**3]], dtype=float)
    coefficients = np.linalg.solve(rows, boundary)  # (6, m), ascending powers
    t = np.asarray(time, dtype=float)[:, None]
    powers = t ** np.arange(6)
    k = np.arange(6)
    value = powers @ coefficients
    velocity = (k[1:] * powers[:, :-1]) @ coefficients[1:]
    acceleration = (k[2:] * (k[2:] - 1) * powers[:, :-2]) @ coefficients[2:]
    return value, velocity, acceleration


def constraint_bias(skeleton: Skeleton, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
    """J̇ q̇ of [Φ_TS, Φ_AI]: Φ̈ at q̈ = 0 (SPEC §1, Eq 4.2), exactly.

    Φ = (p - c)ᵀ E (p - c) - 1 gives Φ̈ = 2 ṗᵀ E ṗ + 2 (p - c)ᵀ E p̈, and p̈ = J_p q̈ + a_p with
    a_p Pinocchio's classical acceleration of the landmark frame at q̈ = 0.
    """
    model, data = skeleton.pin_model, skeleton.pin_data
    # revolute joints only: one velocity per coordinate, in the configuration's order
    pin.forwardKinematics(model, data, skeleton.to_pinocchio(q), skeleton.to_pinocchio(qdot),
                          np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    bias = np.empty(2)
    for i, (code, ellipsoid) in enumerate(zip(_CONSTRAINED, (skeleton.model.ribcage_ts,
                                                             skeleton.model.ribcage_ai))):
        frame = model.getFrameId(f"landmark_{code}")
        weights = 1.0 / ellipsoid.semi_axes**2
        offset = data.oMf[frame].translation - ellipsoid.center
        velocity = pin.getFrameVelocity(model, data, frame, pin.LOCAL_WORLD_ALIGNED).linear
        acceleration = pin.getFrameClassicalAcceleration(model, data, frame,
                                                         pin.LOCAL_WORLD_ALIGNED).linear
        bias[i] = 2.0 * velocity @ (weights * velocity) + 2.0 * offset @ (weights * acceleration)
    return bias


def solve_dependent(skeleton: Skeleton, q: np.ndarray, *, where: str = "posture",
                    max_iterations: int = 30) -> np.ndarray:
    """q with the DEPENDENT coordinates solved from Φ_TS = Φ_AI = 0 by Newton's method with the
    analytic Jacobian (SPEC §1), starting from their values in ``q``; ``where`` names the sample
    in the error raised when the scapula cannot reach the ribcage."""
    q = np.array(q, dtype=float)
    for _ in range(max_iterations):
        phi = skeleton.constraints(q)
        if np.max(np.abs(phi)) < CONSTRAINT_TOLERANCE:
            return q
        q[_DEP] -= np.linalg.solve(skeleton.constraint_jacobian(q)[:, _DEP], phi)
        if not np.all(np.isfinite(q)):
            break
    raise SolverError(f"{where}: no scapula posture satisfies both constraints "
                      f"(|Φ| = {np.max(np.abs(skeleton.constraints(q))):.3g} after "
                      f"{max_iterations} Newton steps on {', '.join(DEPENDENT)}); the prescribed "
                      f"girdle coordinates may be out of reach: "
                      + ", ".join(f"{c} = {np.degrees(q[COORDINATES.index(c)]):.2f}°"
                                  for c in _GIRDLE_INDEPENDENT))


def constrained_motion(skeleton: Skeleton, time: np.ndarray, q_independent: np.ndarray,
                       qdot_independent: np.ndarray, qddot_independent: np.ndarray,
                       dependent_guess: Sequence[float] = (0.0, 0.0)) -> Motion:
    """The feasible motion with the INDEPENDENT coordinates given (each (n, 9), rad, rad/s,
    rad/s²): DEPENDENT solved at every sample (warm-started from the previous one), their
    velocities from J q̇ = 0 and accelerations from J q̈ = -J̇ q̇ (SPEC §4). A coordinate the
    motion takes outside the model's range gives a RangeWarning naming it and the sample: the
    motion is still feasible on the thorax, but MuJoCo's joint limits would stop it."""
    time = np.asarray(time, dtype=float)
    n = time.size
    q, qdot, qddot = (np.zeros((n, len(COORDINATES))) for _ in range(3))
    q[:, _IND], qdot[:, _IND], qddot[:, _IND] = q_independent, qdot_independent, \
        qddot_independent
    guess = np.asarray(dependent_guess, dtype=float)
    for i in range(n):
        q[i, _DEP] = guess
        q[i] = solve_dependent(skeleton, q[i], where=f"sample {i} (t = {time[i]:.4g} s)")
        guess = q[i, _DEP]
        jac = skeleton.constraint_jacobian(q[i])
        qdot[i, _DEP] = np.linalg.solve(jac[:, _DEP], -jac[:, _IND] @ qdot[i, _IND])
        bias = constraint_bias(skeleton, q[i], qdot[i])
        qddot[i, _DEP] = np.linalg.solve(jac[:, _DEP], -jac[:, _IND] @ qddot[i, _IND] - bias)
    for message in range_violations(skeleton, time, q):
        warnings.warn(f"generated motion: {message}", RangeWarning, stacklevel=2)
    return Motion(time, q, qdot, qddot)


def generate_motion(skeleton: Skeleton, initial: Mapping[str, float],
                    final: Mapping[str, float], duration: float, samples: int, *,
                    initial_velocity: Mapping[str, float] | None = None,
                    final_velocity: Mapping[str, float] | None = None,
                    initial_acceleration: Mapping[str, float] | None = None,
                    final_acceleration: Mapping[str, float] | None = None) -> Motion:
    """A feasible motion from initial and final values of the independent coordinates (thesis
    GUI option 1, SPEC §4): one quintic per INDEPENDENT coordinate over ``duration`` [s] with the
    given end velocities [rad/s] and accelerations [rad/s²] (default 0), ``samples`` samples,
    DEPENDENT solved from the constraints. Values in [rad]; an initial value left out is 0 (the
    rest posture), a final value left out is the initial one; end values outside the
    coordinate ranges are an error."""
    if not (np.isfinite(duration) and duration > 0):
        raise InvalidParameterError(f"duration must be positive, got {duration} s")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2:
        raise InvalidParameterError(f"samples must be an integer >= 2, got {samples!r}")
    start = _independent_values("initial", initial, np.zeros(len(INDEPENDENT)))
    end = _independent_values("final", final, start)
    ends = np.zeros((2, len(COORDINATES)))
    ends[:, _IND] = start, end
    problems = range_violations(skeleton, np.array([0.0, duration]), ends)
    if problems:
        raise InvalidParameterError("prescribed end values outside the coordinate ranges: "
                                    + "; ".join(problems))
    conditions = [_independent_values(label, values, np.zeros(len(INDEPENDENT)))
                  for label, values in (("initial_velocity", initial_velocity),
                                        ("final_velocity", final_velocity),
                                        ("initial_acceleration", initial_acceleration),
                                        ("final_acceleration", final_acceleration))]
    time = np.linspace(0.0, duration, samples)
    value, velocity, acceleration = quintic(time, duration, start, end, conditions[0],
                                            conditions[1], conditions[2], conditions[3])
    return constrained_motion(skeleton, time, value, velocity, acceleration)


def project_derivatives(skeleton: Skeleton, q: np.ndarray, qdot: np.ndarray,
                        qddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocities and accelerations (n, 11) made consistent with the constraints by the
    smallest correction: J q̇ = 0 and J q̈ = -J̇ q̇ at every sample (SPEC §4)."""
    qdot, qddot = np.array(qdot, dtype=float), np.array(qddot, dtype=float)
    for i in range(q.shape[0]):
        jac = skeleton.constraint_jacobian(q[i])
        qdot[i] -= minimum_norm_step(jac, jac @ qdot[i])
        bias = constraint_bias(skeleton, q[i], qdot[i])
        qddot[i] -= minimum_norm_step(jac, jac @ qddot[i] + bias)
    return qdot, qddot


def smooth_motion(skeleton: Skeleton, time: np.ndarray, q: np.ndarray,
                  cutoff: float | None = None,
                  derivative_cutoff: float | None = None) -> Motion:
    """A motion fit for dynamics from sampled coordinates q (n, 11) [rad]: q low-passed
    (``filtering.lowpass``, zero-phase 4th-order Butterworth forward and backward, ``cutoff``
    [Hz], default DEFAULT_CUTOFF; 0 = not smoothed), kept inside the coordinates' ranges and
    moved back onto Φ = 0 by the smallest change (minimum-norm Newton steps); q̇ and q̈ by
    second-order central differences of q low-passed the same way at ``derivative_cutoff`` [Hz]
    (default the lower of ``cutoff`` and DERIVATIVE_CUTOFF; 0 = of q unsmoothed), made
    consistent with the constraints at the smoothed q (J q̇ = 0, J q̈ = -J̇ q̇) by the smallest
    correction (which also takes the place of the Newton steps for that second low-pass).
    Smoothing needs uniformly sampled time."""
    time = np.asarray(time, dtype=float)
    q = np.array(q, dtype=float)
    if time.size < 3:
        raise InvalidParameterError("velocities of a motion need at least 3 samples")
    cutoff = DEFAULT_CUTOFF if cutoff is None else float(cutoff)
    derivative_cutoff = (min(cutoff, DERIVATIVE_CUTOFF) if derivative_cutoff is None
                         else float(derivative_cutoff))
    for name, value in (("smoothing", cutoff), ("derivative", derivative_cutoff)):
        if value < 0 or not np.isfinite(value):
            raise InvalidParameterError(f"{name} cut-off must be >= 0 Hz, got {value}")
    smoothed = _low_passed(skeleton, time, q, cutoff)
    source = (smoothed if derivative_cutoff == cutoff
              else _low_passed(skeleton, time, q, derivative_cutoff, on_constraints=False))
    qdot = np.gradient(source, time, axis=0, edge_order=2)
    qddot = np.gradient(qdot, time, axis=0, edge_order=2)
    qdot, qddot = project_derivatives(skeleton, smoothed, qdot, qddot)
    return Motion(time, smoothed, qdot, qddot)


def _low_passed(skeleton: Skeleton, time: np.ndarray, q: np.ndarray, cutoff: float,
                on_constraints: bool = True) -> np.ndarray:
    """q low-passed at cutoff [Hz] (0: q itself), put back on Φ = 0 (`_on_constraints`)
    unless on_constraints is False."""
    from shoulder_mj.io.filtering import lowpass

    if cutoff == 0:
        return q
    steps = np.diff(time)
    if np.ptp(steps) > 0.01 * steps.mean():
        raise InvalidParameterError(f"smoothing needs uniformly sampled time; steps range "
                                    f"{steps.min():.4g}..{steps.max():.4g} s (use cut-off 0)")
    q = lowpass(q, 1.0 / steps.mean(), cutoff, names=COORDINATES).data
    if not on_constraints:
        return q
    bounds = tuple(np.array(b) for b in zip(*(c.range for c in skeleton.model.coordinates)))
    return np.array([_on_constraints(skeleton, qi, bounds, i, t)
                     for i, (qi, t) in enumerate(zip(q, time))])


def _on_constraints(skeleton: Skeleton, q: np.ndarray, bounds: tuple[np.ndarray, np.ndarray],
                    sample: int, time: float, max_iterations: int = 30) -> np.ndarray:
    """q clipped to the coordinates' ranges (``bounds``: lower, upper), then moved onto Φ = 0
    by minimum-norm Newton steps q -= J⁺ Φ in the coordinates strictly inside their ranges,
    each step clipped again: the ranges are the model's anatomy, so smoothing may not carry a
    posture past them; an error names the ``sample`` and its ``time`` [s]."""
    lower, upper = bounds
    q = np.clip(np.array(q, dtype=float), lower, upper)
    for _ in range(max_iterations):
        phi, jacobian = skeleton.constraints_and_jacobian(q)
        if np.max(np.abs(phi)) < CONSTRAINT_TOLERANCE:
            return q
        inside = np.flatnonzero((q > lower) & (q < upper))
        step = minimum_norm_step(jacobian[:, inside], phi)
        q[inside] = np.clip(q[inside] - step, lower[inside], upper[inside])
    where = f"sample {sample} (t = {time:.4g} s)"
    raise SolverError(f"{where}: the smoothed posture cannot be put back on the ribcage "
                      f"inside the coordinates' ranges "
                      f"(|Φ| = {np.max(np.abs(skeleton.constraints(q))):.3g})")


def range_violations(skeleton: Skeleton, time: np.ndarray, q: np.ndarray) -> list[str]:
    """One message per coordinate that leaves its range, naming its first sample outside."""
    messages = []
    for j, coordinate in enumerate(skeleton.model.coordinates):
        lo, hi = coordinate.range
        outside = np.nonzero((q[:, j] < lo - 1e-9) | (q[:, j] > hi + 1e-9))[0]
        if outside.size:
            i = int(outside[0])
            messages.append(f"{coordinate.name} = {np.degrees(q[i, j]):.2f}° at sample {i} "
                            f"(t = {time[i]:.4g} s) is outside its range "
                            f"[{np.degrees(lo):.1f}°, {np.degrees(hi):.1f}°]")
    return messages


def admissible_motion(skeleton: Skeleton, motion: Motion, project: bool = False) -> Motion:
    """`motion` if every coordinate stays in its range and |Φ| ≤ PHI_TOLERANCE at every
    sample, else an InputFileError naming `motion.source`, the first violation and the count
    (the one check of the API's `analyze` and of the commands that take a motion). With
    `project`, the DEPENDENT coordinates are first solved onto Φ = 0 at every sample and the
    velocities and accelerations made consistent (SPEC §4)."""
    q, source = np.array(motion.q), motion.source
    if project:
        for i in range(q.shape[0]):
            q[i] = solve_dependent(skeleton, q[i],
                                   where=f"{source}: sample {i} (t = {motion.time[i]:.4g} s)")
        motion = Motion(motion.time, q, *project_derivatives(skeleton, q, motion.qdot,
                                                              motion.qddot), source)
    phi = np.abs([skeleton.constraints(posture) for posture in q])
    worst = np.flatnonzero(phi.max(axis=1) > PHI_TOLERANCE)
    if worst.size:
        i = int(worst[0])
        raise InputFileError(
            f"{source}: the scapula leaves the thorax: |Φ_TS|, |Φ_AI| = {phi[i, 0]:.2g}, "
            f"{phi[i, 1]:.2g} at sample {i} (t = {motion.time[i]:.4g} s), beyond {PHI_TOLERANCE:g}"
            f", in {worst.size} of {q.shape[0]} samples; project=True (--project) solves "
            f"{', '.join(DEPENDENT)} onto Φ = 0")
    outside = range_violations(skeleton, motion.time, q)
    if outside:
        raise InputFileError(f"{source}: {outside[0]}" + (
            f" (and {len(outside) - 1} more coordinates)" if len(outside) > 1 else ""))
    return motion


def landmark_trajectories(skeleton: Skeleton | ShoulderModel | Scaling, motion: Motion,
                          codes: Sequence[str]) -> MarkerTrajectories:
    """Landmark positions along a motion, in the thorax frame [m] (forward kinematics ξ(q),
    Eq 4.1), e.g. as noise-free synthetic markers; of a Skeleton or of a model."""
    skeleton = skeleton_of(skeleton)
    positions = np.array([[p for p in skeleton.landmark_positions(q, codes).values()]
                          for q in motion.q])
    rate = 1.0 / np.mean(np.diff(motion.time)) if motion.time.size > 1 else 1.0
    return MarkerTrajectories(tuple(codes), motion.time, positions, rate)


def write_motion(path: str | Path, motion: Motion, name: str = "shoulder_mj motion") -> None:
    """Write an OpenSim .mot: time [s], the 11 coordinates [rad], ``<coordinate>_speed`` [rad/s]
    and ``<coordinate>_accel`` [rad/s²]; header inDegrees=no."""
    columns = ("time", *COORDINATES, *(c + SPEED_SUFFIX for c in COORDINATES),
               *(c + ACCEL_SUFFIX for c in COORDINATES))
    data = np.column_stack([motion.time, motion.q, motion.qdot, motion.qddot])
    write_storage(path, Storage(columns, data, False, name,
                                {"units": "s, rad, rad/s, rad/s^2"}))


def read_posture(path: str | Path, model) -> np.ndarray:
    """q (11,) [rad] of a posture file: TOML ``coordinate = degrees`` (others 0), each a finite
    number inside the coordinate's range in `model` (a ShoulderModel)."""
    table = read_toml(path, "posture")
    q = np.zeros(len(COORDINATES))
    for name, degrees in table.items():
        if name not in COORDINATES:
            raise InputFileError(f"{path}: unknown coordinate {name!r}; known: "
                                 + ", ".join(COORDINATES))
        j = COORDINATES.index(name)
        q[j] = np.radians(toml_number(degrees, f"{path}: {name}"))
        lo, hi = model.coordinates[j].range
        if not lo - 1e-9 <= q[j] <= hi + 1e-9:
            raise InputFileError(f"{path}: {name} = {degrees}° is outside its range "
                                 f"[{np.degrees(lo):.1f}°, {np.degrees(hi):.1f}°]")
    return q


def read_motion(path: str | Path, skeleton: Skeleton | ShoulderModel | Scaling | None = None,
                cutoff: float | None = None) -> Motion:
    """Read a motion .mot / .sto: time [s] and the 11 coordinates, in degrees or radians as its
    inDegrees header says. ``<coordinate>_speed`` and ``<coordinate>_accel`` columns (as
    ``write_motion`` writes them) are used when both are present; otherwise (e.g. an OpenSim IK
    result, coordinates only) q̇ and q̈ come from the cubic spline through q (not-a-knot ends),
    made consistent with the constraints of `skeleton` (or of a model; default the generic one)
    by the smallest correction (``project_derivatives``). The spline differentiates whatever
    noise q carries: smooth measured q first, or give ``cutoff`` [Hz] to get the derivatives
    from ``smooth_motion`` instead (0: central differences of q as written)."""
    storage = read_storage(path)
    missing = [c for c in ("time", *COORDINATES) if c not in storage.columns]
    if missing:
        raise InputFileError(f"{path}: not a shoulder_mj motion: missing columns "
                             f"{', '.join(missing)}")
    rates = {}
    for suffix in (SPEED_SUFFIX, ACCEL_SUFFIX):
        names = [c + suffix for c in COORDINATES]
        present = [c for c in names if c in storage.columns]
        if present and len(present) < len(names):
            raise InputFileError(f"{path}: has {present[0]} but not "
                                 + ", ".join(c for c in names if c not in storage.columns))
        rates[suffix] = names if present else None
    angular = [*COORDINATES, *(c for names in rates.values() if names for c in names)]
    for name in ("time", *angular):
        bad = np.flatnonzero(~np.isfinite(storage.column(name)))
        if bad.size:
            i = int(bad[0])
            raise InputFileError(f"{path}: column {name}, data row {i + 1} (time "
                                 f"{storage.time[i]:g} s): {storage.column(name)[i]} is not "
                                 f"finite ({bad.size} non-finite values in this column)")
    storage = in_radians(storage, angular)
    q = np.column_stack([storage.column(c) for c in COORDINATES])
    try:
        if (rates[SPEED_SUFFIX] is None or rates[ACCEL_SUFFIX] is None) and cutoff is not None:
            return replace(smooth_motion(skeleton_of(skeleton), storage.time, q, cutoff),
                           source=str(path))
        if rates[SPEED_SUFFIX] is None or rates[ACCEL_SUFFIX] is None:
            if storage.time.size < 4:
                raise InvalidParameterError(f"{storage.time.size} samples: q̇ and q̈ need at "
                                            "least 4")
            spline = CubicSpline(storage.time, q, axis=0)
            derivatives = project_derivatives(skeleton_of(skeleton), q, spline(storage.time, 1),
                                              spline(storage.time, 2))
        else:
            derivatives = [np.column_stack([storage.column(c) for c in names])
                           for names in rates.values()]
        return Motion(storage.time, q, *derivatives, str(path))
    except (ValueError, SolverError) as exc:  # InvalidParameterError included
        raise InputFileError(f"{path}: {exc}") from None


def _independent_values(label: str, values: Mapping[str, float] | None,
                        default: np.ndarray) -> np.ndarray:
    out = np.array(default, dtype=float)
    for name, value in (values or {}).items():
        if name in DEPENDENT:
            raise InvalidParameterError(f"{label}: {name} is solved from the scapulothoracic "
                                        f"constraints; prescribe only: {', '.join(INDEPENDENT)}")
        if name not in INDEPENDENT:
            raise InvalidParameterError(f"{label}: unknown coordinate {name!r}; known: "
                                        + ", ".join(INDEPENDENT))
        if not np.isfinite(value):
            raise InvalidParameterError(f"{label}: {name} = {value} is not finite")
        out[INDEPENDENT.index(name)] = float(value)
    return out
