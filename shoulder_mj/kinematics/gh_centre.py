"""GH centre from the whole trial and the whole model, without scapula tracking (issue 17).

Eq 4.3–4.5 (``gh_estimation.estimate_gh``) uses four markers of one frame; its error is about
3 × the skin artefact, because the scapula circle crosses the humerus circle at a grazing angle
(benchmarks/README_kinematics.md). This estimator uses what else is known:

1. the whole trial: the bones move smoothly and GH is fixed in the scapula and the humerus, so
   every marker and the thorax pose are fitted over the trial by cubic least-squares B-splines
   (knots every ``marker_spacing`` / ``pose_spacing`` s), robust to outlier frames (Huber
   weights by frame, iteratively reweighted);
2. the whole model: per frame the multi-segment optimisation (Eq 4.6, ``MultiSegmentIK``) of
   SC, AC, AA, EM, EL, US, RS with GH, TS, AI as model points, so the scapulothoracic
   constraints tie the scapula to the thorax; the rhythm (Ludewig 2009) gives GH, TS, AI at
   the trial-fitted humerothoracic elevation as soft targets (``rhythm_weight``), and
   sc_axial_rotation, which no marker sees;
3. the thorax markers: the thorax pose (Kabsch fit of IJ, PX, C7, T8) smoothed over the trial.

GH is the model's at the reconstructed postures, fitted over the trial once more (frames where
the optimisation did not converge get weight 0), and carried back to the laboratory frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import make_lsq_spline
from scipy.spatial.transform import Rotation

from shoulder_mj.choices import GH_ESTIMATORS
from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.kinematics.gh_estimation import GHEstimate, SubjectGeometry, estimate_gh
from shoulder_mj.kinematics.multisegment_ik import (MultiSegmentIK, ThoraxPose,
                                                    humerothoracic_elevation, thorax_pose)
from shoulder_mj.kinematics.motion import INDEPENDENT, solve_dependent
from shoulder_mj.io.markers import MarkerTrajectories
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.rhythm import RhythmMapping, elevation_path
from shoulder_mj.model.skeleton import Skeleton


MODEL_MARKERS: tuple[str, ...] = ("SC", "AC", "AA", "EM", "EL", "US", "RS")
"""Markers of the model fit (SC used when present)."""

MARKER_SPACING = 0.5
"""Knot spacing [s] of the marker and GH fits: a cubic spline with knots every 0.5 s follows
motions up to about 1 Hz; faster artefact averages out."""

MIN_INTERVALS = 6
"""Knot intervals of the marker and GH fits in the shortest trials: a rest-to-rest movement
needs about six cubic pieces (a 150° flexion in 1 s: GH 6 mm off with 2 pieces, 0.2 mm with
6, without artefact)."""

POSE_SPACING = 3.0
"""Knot spacing [s] of the thorax-pose fit: the trunk moves slowly during arm motions."""

RHYTHM_WEIGHT = 0.3
"""Weight of the rhythm's GH, TS, AI against 1 for each marker (benchmarks/README_kinematics.md:
0.3 helps on the rhythm and costs < 1 mm off it)."""

_IK_TOLERANCE = 1e-4  # [m] a step moving no landmark more than 0.1 mm ends a frame's fit
_IK_ITERATIONS = 300
_HUBER = 1.345  # Huber constant in robust standard deviations (95 % efficiency)


@dataclass(frozen=True, eq=False)
class TrialGHEstimate:
    """GH (n, 3) [m] in the laboratory frame and in the trial-fitted thorax frame; the final
    robust weight of every frame in the GH fit (n,) (0: outlier or unconverged frame); the
    number of frames where the model fit did not converge."""

    gh: np.ndarray
    gh_thorax: np.ndarray
    frame_weights: np.ndarray
    unconverged: int

    def summary(self) -> str:
        """One line for the `ik` report."""
        low = int(np.sum(self.frame_weights < 0.5))
        return (f"GH estimated over the trial with the model (issue 17): {low} of "
                f"{self.gh.shape[0]} frames down-weighted as outliers, {self.unconverged} "
                "unconverged")


def robust_spline_fit(time: np.ndarray, values: np.ndarray, knot_spacing: float, *,
                      weights: np.ndarray | None = None, iterations: int = 5
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Cubic least-squares B-spline through ``values`` (n, ...) over ``time`` (n,) [s], interior
    knots every ``knot_spacing`` [s] or so, frames reweighted by Huber on their residual norm
    (scale: 1.4826 × median residual). Returns the fitted values and the final frame weights
    (``weights`` (n,) ≥ 0 multiply them: 0 excludes a frame)."""
    time = np.asarray(time, dtype=float)
    values = np.asarray(values, dtype=float)
    n = time.size
    if n < 8 or values.shape[0] != n:
        raise InvalidParameterError(f"a trial fit needs at least 8 frames with one value each, "
                                    f"got {n} times and {values.shape[0]} values")
    if not knot_spacing > 0:
        raise InvalidParameterError(f"knot spacing must be positive, got {knot_spacing} s")
    intervals = int(np.clip(round((time[-1] - time[0]) / knot_spacing), 1, n // 4))
    inner = np.linspace(time[0], time[-1], intervals + 1)[1:-1]
    knots = np.concatenate([np.full(4, time[0]), inner, np.full(4, time[-1])])
    prior = np.ones(n) if weights is None else np.asarray(weights, dtype=float)
    flat = values.reshape(n, -1)
    robust = np.ones(n)
    for _ in range(iterations):
        spline = make_lsq_spline(time, flat, knots, k=3, w=prior * robust)
        residual = np.linalg.norm(spline(time) - flat, axis=1)
        scale = _HUBER * 1.4826 * np.median(residual[prior > 0])
        robust = np.where(residual <= scale, 1.0, scale / np.maximum(residual, 1e-300))
    return spline(time).reshape(values.shape), prior * robust


def smooth_pose(pose: ThoraxPose, time: np.ndarray, knot_spacing: float) -> ThoraxPose:
    """The thorax pose fitted over the trial: rotation vectors about the trial's mean rotation
    and translations by ``robust_spline_fit``; residuals kept from the per-frame fit."""
    # a copy: SciPy before 1.14 refuses a read-only array (a broadcast pose, say)
    rotations = Rotation.from_matrix(np.array(pose.rotation))
    mean = rotations.mean()
    vectors, _ = robust_spline_fit(time, (mean.inv() * rotations).as_rotvec(), knot_spacing)
    translation, _ = robust_spline_fit(time, pose.translation, knot_spacing)
    return ThoraxPose((mean * Rotation.from_rotvec(vectors)).as_matrix(), translation,
                      pose.markers, pose.residuals)


def trial_circle_gh(ac: np.ndarray, aa: np.ndarray, em: np.ndarray, el: np.ndarray,
                    time: np.ndarray, skeleton: Skeleton,
                    marker_spacing: float = MARKER_SPACING) -> np.ndarray:
    """Eq 4.3–4.5 over the trial (n, 3) [m]: the four markers fitted over the trial, the
    circles' GH per frame, that fitted over the trial again (robust)."""
    fitted = [robust_spline_fit(time, p, marker_spacing)[0] for p in (ac, aa, em, el)]
    lm = skeleton.model.landmarks
    per_frame = estimate_gh(*fitted, SubjectGeometry.from_model(skeleton.model),
                            first_guess=fitted[0][0] + lm["GH"] - lm["AC"]).gh
    return robust_spline_fit(time, per_frame, marker_spacing)[0]


def rhythm_postures(skeleton: Skeleton, elevation: np.ndarray) -> np.ndarray:
    """Postures (n, 11) [rad] whose girdle follows the rhythm at each humerothoracic
    ``elevation`` [rad] (on the ribcage; GH and forearm angles of a frontal elevation)."""
    elevation = np.asarray(elevation, dtype=float)
    top = max(float(elevation.max(initial=0.0)), np.radians(10.0))
    independent = elevation_path(RhythmMapping(skeleton), 0.0, 0.0, top).evaluate(elevation)
    columns = [COORDINATES.index(c) for c in INDEPENDENT]
    q = np.zeros(len(COORDINATES))
    out = np.empty((elevation.size, len(COORDINATES)))
    for i, row in enumerate(independent):
        q[columns] = row  # dependent coordinates warm-started from the previous frame
        q = out[i] = solve_dependent(skeleton, q, where=f"rhythm at frame {i}")
    return out


def estimate_gh_trial(markers: MarkerTrajectories, skeleton: Skeleton, *,
                      marker_spacing: float = MARKER_SPACING, pose_spacing: float = POSE_SPACING,
                      rhythm_weight: float = RHYTHM_WEIGHT) -> TrialGHEstimate:
    """GH (module docstring) from laboratory-frame markers: at least three of IJ, PX, C7, T8
    and AC, AA, EM, EL, US, RS (SC when present), no gaps. Knots every ``marker_spacing`` [s]
    (at most 1/MIN_INTERVALS of the trial) and ``pose_spacing`` [s]; ``rhythm_weight`` of the
    rhythm's GH, TS, AI (0: no rhythm but sc_axial_rotation)."""
    needed = ("AC", "AA", "EM", "EL", "US", "RS")
    missing = [c for c in needed if c not in markers.names]
    if missing:
        raise InputFileError(f"the trial GH estimate needs {', '.join(missing)}; the markers "
                             f"have {', '.join(markers.names)}")
    if not (np.isfinite(rhythm_weight) and rhythm_weight >= 0):
        raise InvalidParameterError(f"rhythm weight must be >= 0, got {rhythm_weight}")
    if np.isnan(markers.positions).any():
        raise InvalidParameterError("the trial GH estimate needs markers without gaps: fill "
                                    "them first")
    time = markers.time
    marker_spacing = min(marker_spacing, (time[-1] - time[0]) / MIN_INTERVALS)
    fitted = MarkerTrajectories(markers.names, time, np.stack(
        [robust_spline_fit(time, markers.marker(c), marker_spacing)[0] for c in markers.names],
        axis=1), markers.rate)
    pose = smooth_pose(thorax_pose(fitted, skeleton), time, pose_spacing)
    thorax = MarkerTrajectories(fitted.names, time, pose.to_thorax(fitted.positions),
                                markers.rate)
    p = {c: thorax.marker(c) for c in ("AC", "AA", "EM", "EL")}
    start = trial_circle_gh(p["AC"], p["AA"], p["EM"], p["EL"], time, skeleton, marker_spacing)
    elevation = robust_spline_fit(time, humerothoracic_elevation(
        {"GH": start, "EM": p["EM"], "EL": p["EL"]}, skeleton), marker_spacing)[0]
    rhythm = rhythm_postures(skeleton, elevation)
    codes = tuple(c for c in MODEL_MARKERS if c in thorax.names)
    targets = thorax.subset(codes).positions
    weights = None
    if rhythm_weight > 0:
        codes += ("GH", "TS", "AI")
        weights = {c: rhythm_weight for c in ("GH", "TS", "AI")}
        model_points = np.array([list(skeleton.landmark_positions(q, ("GH", "TS", "AI"))
                                      .values()) for q in rhythm])
        targets = np.concatenate([targets, model_points], axis=1)
    ik = MultiSegmentIK(skeleton, codes, weights, displacement_tolerance=_IK_TOLERANCE,
                        max_iterations=_IK_ITERATIONS)
    axial = rhythm[:, [COORDINATES.index("sc_axial_rotation")]]
    fit = ik.solve(time, targets, prescribed_values=axial, start=rhythm[0])
    q, converged = fit.q, fit.converged
    model_gh = np.array([skeleton.landmark_positions(qi, ("GH",))["GH"] for qi in q])
    gh, frame_weights = robust_spline_fit(time, model_gh, marker_spacing,
                                          weights=converged.astype(float))
    return TrialGHEstimate(pose.to_lab(gh[:, None])[:, 0], gh, frame_weights,
                           int(np.sum(~converged)))


def estimate_missing_gh(lab: MarkerTrajectories, thorax: MarkerTrajectories, pose: ThoraxPose,
                        skeleton: Skeleton, estimator: str = GH_ESTIMATORS[0]
                        ) -> tuple[np.ndarray, TrialGHEstimate | GHEstimate]:
    """GH (n, 3) [m] in the thorax frame of ``pose`` by ``estimator`` (GH_ESTIMATORS), from the
    laboratory-frame markers ``lab`` and the same in the thorax frame, ignoring any GH, TS, AI
    among them; and the estimator's detailed result (with ``summary()``). The seam `ik` calls."""
    if estimator == "per-frame":
        p = {c: thorax.marker(c) for c in ("AC", "AA", "EM", "EL")}
        lm = skeleton.model.landmarks
        estimate = estimate_gh(p["AC"], p["AA"], p["EM"], p["EL"],
                               SubjectGeometry.from_model(skeleton.model),
                               first_guess=p["AC"][0] + lm["GH"] - lm["AC"])
        return estimate.gh, estimate
    if estimator != "trial-model":
        raise InvalidParameterError(f"unknown GH estimator {estimator!r}; known: "
                                    + ", ".join(GH_ESTIMATORS))
    used = tuple(c for c in lab.names if c not in ("GH", "TS", "AI"))
    estimate = estimate_gh_trial(lab.subset(used), skeleton)
    return pose.to_thorax(estimate.gh[:, None])[:, 0], estimate
