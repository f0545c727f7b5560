"""A subject model fitted to one marker trial (SPEC §3 and §4; docs/real_subject.md).

Per-segment factors from the markers' distances first (``scaling.marker_scale_factors``: the
thorax, the scapula and the humerus where two markers lie on them). The clavicle carries no
marker: its factor, the scapula's three factors along the thorax axes and the ribcage ellipsoid
(centre and semi-axes; TS and AI keep their dilations through the rest posture) are then fitted
together so that Eq 4.6 on FIT_FRAMES frames spread over the trial leaves the smallest weighted
marker residuals: an outer least-squares problem over those ten numbers whose residuals are the
inner IK's (``reconstruction.reconstruct``). So the measured scapula is reachable on the ribcage
and the clavicle spans the measured IJ/C7-AA distances. The result is a Subject file
(``model.subject.write_subject``) every command rebuilds the same model from.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from shoulder_mj.errors import InputFileError, SolverError
from shoulder_mj.io.markers import (MarkerMapping, MarkerTrajectories, marker_definitions,
                                    resolved_landmarks)
from shoulder_mj.kinematics.reconstruction import PreparedMarkers, prepare_markers, reconstruct
from shoulder_mj.kinematics.scaling import Scaling, marker_scale_factors, scale_with_factors
from shoulder_mj.model.definition import Ellipsoid, ShoulderModel
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.model.subject import HumerusDistances, Subject, generic_subject

FIT_FRAMES = 12
"""Frames (evenly spread over the trial) the outer fit solves Eq 4.6 on."""
FIT_ITERATIONS = 8
"""Outer least-squares iterations (each costs 11 IK solves of FIT_FRAMES frames)."""
FAILED_RESIDUAL = 1.0
"""[m] the residual of every marker where the inner IK cannot place the scapula."""

CLAVICLE_RANGE = (0.7, 1.5)
SCAPULA_RANGE = (0.6, 1.4)
RIBCAGE_SHIFT_M = 0.05
"""Largest move of the ribcage centre from the thorax-scaled generic one [m] ..."""
RIBCAGE_RATIO = (0.7, 1.4)
"""... and range of its semi-axes against the generic ones."""


@dataclass(frozen=True, eq=False)
class SubjectFit:
    """The fitted model (``scaling``), the subject file's content (``subject``), the frames the
    fit solved, and the rms marker residual [m] per marker on them before (distance factors
    only, the clavicle at the thorax's) and after the fit."""

    scaling: Scaling
    subject: Subject
    frames: np.ndarray
    before: dict[str, float]
    after: dict[str, float]
    evaluations: int

    def summary(self) -> list[str]:
        """Report lines: the factors, the ribcage, the residuals before and after."""
        rib = self.subject.ribcage
        return [
            f"subject fitted on {self.frames.size} frames ({self.evaluations} IK solves of them)",
            *(f"  {body:8s} " + " ".join(f"{f:.4f}" for f in factors)
              for body, factors in self.subject.segment_factors.items()),
            "  ribcage centre [mm] " + " ".join(f"{1e3 * v:.1f}" for v in rib.center)
            + ", semi-axes [mm] " + " ".join(f"{1e3 * v:.1f}" for v in rib.semi_axes),
            "  rms residual on those frames [mm], distance factors -> fitted: " + ", ".join(
                f"{name} {1e3 * self.before[name]:.1f} -> {1e3 * self.after[name]:.1f}"
                for name in self.after),
        ]


def with_measured_humerus(subject: Subject, prepared: PreparedMarkers, trial: str) -> Subject:
    """``subject`` carrying the GH-EM, GH-EL distances the tracked-scapula GH estimate of
    ``prepared`` took on ``trial`` (its ``[gh_estimate]`` table; unchanged when that estimate
    did not run), so that every later trial of the subject uses them (issue 28)."""
    if prepared.humerus_distances is None:
        return subject
    return replace(subject, gh_estimate=HumerusDistances(*prepared.humerus_distances, trial))


def fit_subject(model: ShoulderModel, markers: MarkerTrajectories,
                mapping: MarkerMapping | None = None,
                weights: Mapping[str, float] | None = None, *,
                frames: int = FIT_FRAMES, iterations: int = FIT_ITERATIONS,
                source: str = "markers") -> SubjectFit:
    """Fit the subject of one trial (module docstring): ``markers`` as read (lab labels renamed
    by ``mapping``), ``weights`` per marker as for the IK (default 1)."""
    definitions = marker_definitions(markers.names, mapping)
    try:
        distance = marker_scale_factors(model, markers, definitions)
    except InputFileError as exc:
        raise InputFileError(f"{source}: {exc}") from None
    factors = {body: f.factors for body, f in distance.items()}
    sample = _sample(markers.subset(tuple(definitions)), frames, source)
    weights = dict(weights or {})
    start = _start(model, sample, definitions, factors)
    lower = np.r_[CLAVICLE_RANGE[0], np.full(3, SCAPULA_RANGE[0]), np.full(3, -RIBCAGE_SHIFT_M),
                  np.full(3, RIBCAGE_RATIO[0])]
    upper = np.r_[CLAVICLE_RANGE[1], np.full(3, SCAPULA_RANGE[1]), np.full(3, RIBCAGE_SHIFT_M),
                  np.full(3, RIBCAGE_RATIO[1])]
    start = np.clip(start, lower + 1e-6, upper - 1e-6)
    before_x = np.r_[factors["thorax"].mean(), factors["scapula"], np.zeros(3), np.ones(3)]
    warm: dict[str, np.ndarray] = {}  # each solve starts from the last one's postures
    # the inner IK sees the skeleton only: its evaluations scale the model without muscles
    # and obstacles (most of a scaling's cost), whose kinematics are the same
    skeletal = replace(model, muscles={}, obstacles={})
    before = _residuals(_scaling(skeletal, factors, before_x), sample, mapping, weights, warm)
    if before is None:
        raise InputFileError(f"{source}: the scaled generic model cannot place the scapula on "
                             "the ribcage in the frames of the fit")
    count = [1]

    def residuals(x: np.ndarray) -> np.ndarray:
        count[0] += 1
        found = _residuals(_scaling(skeletal, factors, x), sample, mapping, weights, warm)
        return np.full(before[0].size, FAILED_RESIDUAL) if found is None else found[0]

    solution = least_squares(residuals, start, bounds=(lower, upper), diff_step=1e-3,
                             max_nfev=iterations, x_scale=np.r_[0.1, np.full(3, 0.1),
                                                                np.full(3, 0.01),
                                                                np.full(3, 0.1)])
    scaling = _scaling(model, factors, solution.x)
    names, after = _residuals(scaling, sample, mapping, weights, warm)[1:]
    return SubjectFit(scaling, scaling.subject, _frame_indices(markers, frames),
                      dict(zip(names, before[2])), dict(zip(names, after)), count[0] + 1)


def _frame_indices(markers: MarkerTrajectories, frames: int) -> np.ndarray:
    """Up to ``frames`` frames evenly spread over those where every marker is present."""
    complete = np.flatnonzero(np.isfinite(markers.positions).all(axis=(1, 2)))
    if complete.size == 0:
        return complete
    return complete[np.unique(np.linspace(0, complete.size - 1, frames).round().astype(int))]


def _sample(markers: MarkerTrajectories, frames: int, source: str) -> MarkerTrajectories:
    """The fit's frames as trajectories of their own (time as in the trial, rate nominal)."""
    chosen = _frame_indices(markers, frames)
    if chosen.size < 2:
        raise InputFileError(f"{source}: fewer than 2 frames have every marker; cannot fit "
                             "the subject")
    return MarkerTrajectories(markers.names, markers.time[chosen], markers.positions[chosen],
                              markers.rate, markers.units)


def _start(model: ShoulderModel, sample: MarkerTrajectories,
           definitions: Mapping[str, Mapping[str, float]],
           factors: Mapping[str, np.ndarray]) -> np.ndarray:
    """Start of the outer fit: the clavicle stretched by the median ratio of the measured IJ-AA
    and C7-AA distances to the (thorax-scaled) model's, the scapula's distance factors, the
    ribcage as the thorax scaling carries it."""
    landmarks = resolved_landmarks(sample, definitions)
    ratios = [np.nanmedian(np.linalg.norm(landmarks["AA"] - landmarks[code], axis=1))
              / np.linalg.norm((model.landmarks["AA"] - model.landmarks[code])
                               * factors["thorax"])
              for code in ("IJ", "C7") if {code, "AA"} <= landmarks.keys()]
    clavicle = float(np.mean(ratios)) if ratios else float(factors["thorax"].mean())
    return np.r_[clavicle, factors["scapula"], np.zeros(3), np.ones(3)]


def _scaling(model: ShoulderModel, factors: Mapping[str, np.ndarray], x: np.ndarray) -> Scaling:
    """The model of outer parameters x = [clavicle factor, scapula factors (3), ribcage centre
    shift (3) [m], semi-axis ratios (3)]."""
    fitted = {**factors, "clavicle": np.full(3, x[0]), "scapula": np.asarray(x[1:4])}
    segment_factors = {body: tuple(float(v) for v in f) for body, f in fitted.items()}
    thorax = np.asarray(fitted["thorax"])
    ribcage = Ellipsoid(model.ribcage.center * thorax + np.asarray(x[4:7]),
                        model.ribcage.semi_axes * np.asarray(x[7:10]))
    generic = generic_subject(model)
    subject = Subject(generic.gender, generic.height_m, generic.weight_kg,
                      generic.shoulder_width_m, segment_factors=segment_factors,
                      ribcage=ribcage, source="the trial's subject fit")
    return scale_with_factors(model, segment_factors, subject, "fitted to a marker trial")


def _residuals(scaling: Scaling, sample: MarkerTrajectories, mapping: MarkerMapping | None,
               weights: Mapping[str, float], warm: dict[str, np.ndarray]
               ) -> tuple[np.ndarray, tuple[str, ...], np.ndarray] | None:
    """Weighted residuals (sqrt(w) d, flattened) of Eq 4.6 on the sample, the marker names and
    their rms [m]; None when the scapula cannot reach the ribcage. ``warm["q"]``: the postures
    (n, 11) the solve starts from, replaced by its own."""
    try:
        skeleton = Skeleton(scaling.model)
        prepared = prepare_markers(sample, skeleton, mapping=mapping, cutoff=None)
        result = reconstruct(prepared, skeleton, weights=weights, start=warm.get("q")).result
        warm["q"] = result.q
    except (SolverError, ValueError):
        return None
    scale = np.sqrt([weights.get(name, 1.0) for name in result.markers])
    rms = np.sqrt(np.mean(result.residuals**2, axis=0))
    return (result.residuals * scale).ravel(), result.markers, rms
