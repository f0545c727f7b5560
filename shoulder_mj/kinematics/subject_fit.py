"""A subject model fitted to one marker trial (SPEC §3 and §4; docs/real_subject.md).

Per-segment factors from the markers' distances first (``scaling.marker_scale_factors``: the
thorax, the scapula and the humerus where two markers lie on them). The clavicle carries no
marker: its factor, the scapula's three factors along the thorax axes and the ribcage ellipsoid
(centre and semi-axes; TS and AI keep their dilations through the rest posture) are then fitted
together so that Eq 4.6 on FIT_FRAMES frames spread over the trial leaves the smallest weighted
marker residuals: an outer least-squares problem over those ten numbers whose residuals are the
inner IK's (``reconstruction.reconstruct``), its Jacobian from the IK optimum's first-order
move (``_Problem``). Without a GH marker the scapula keeps its distance factors (GH is then
estimated from the model's scapula, which the fit would otherwise move to meet its own
estimate). So the measured scapula is reachable on the ribcage and the clavicle spans the
measured IJ/C7-AA distances. Last, the skin marker over AA (PLACED_MARKERS) is placed on the
fitted scapula (``_placed_markers``, the Subject's ``marker_points``, as OpenSim's Scale tool
places a model's markers), at the offset from its landmark that leaves the smallest weighted
residuals of Eq 4.6 on the fit's frames with the postures solved anew (a least squares over the
offset, PLACEMENT_ITERATIONS), no farther than MARKER_OFFSET_LIMIT_M from the landmark. The bones
keep their landmarks. TS and AI keep theirs as marker points: they are the points that touch the
ribcage, which the fit has just placed, and with all three scapula markers free the scapula's mean
turn would be absorbed into them. `gu` stays at the head centre (PLACED_MARKERS' note). The
result is a Subject file (``model.subject.write_subject``) every command rebuilds the same model
from.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from shoulder_mj.errors import InputFileError, SolverError
from shoulder_mj.io.markers import (MarkerMapping, MarkerTrajectories, marker_definitions,
                                    resolved_landmarks)
from shoulder_mj.kinematics.multisegment_ik import MultiSegmentIK
from shoulder_mj.kinematics.reconstruction import (PreparedMarkers, Reconstruction,
                                                   clean_markers, prepare_markers,
                                                   reconstruct)
from shoulder_mj.kinematics.scaling import Scaling, marker_scale_factors, scale_with_factors
from shoulder_mj.model.definition import Ellipsoid, ShoulderModel, dilation_through
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.model.subject import (MARKER_OFFSET_LIMIT_M, HumerusDistances, Subject,
                                       generic_subject)

FIT_FRAMES = 12
"""Frames (evenly spread over the trial) the outer fit solves Eq 4.6 on."""
FIT_ITERATIONS = 10
"""Most solves of the outer least squares (each an IK solve of FIT_FRAMES frames; its
Jacobians cost about three more, ``_Problem.jacobian``)."""
FIT_TOLERANCE = 1e-2
"""The outer fit stops when a step lowers the weighted squared residuals by less than this
fraction (their rms by less than half of it)."""
FAILED_RESIDUAL = 1.0
"""[m] the residual of every marker where the inner IK cannot place the scapula."""

CLAVICLE_RANGE = (0.7, 1.5)
SCAPULA_RANGE = (0.6, 1.4)
RIBCAGE_SHIFT_M = 0.05
"""Largest move of the ribcage centre from the thorax-scaled generic one [m] ..."""
RIBCAGE_RATIO = (0.7, 1.4)
"""... and range of its semi-axes against the generic ones."""
PLACED_MARKERS: tuple[str, ...] = ("AA",)
"""Landmarks whose marker the fit places on the fitted bone (module docstring). Not GH: the
lab's `gu` is a point of the humerus's marker frame, and placing it there (9-13 mm off the head
centre) lowers gu by 1.4-3.9 mm on the Seth 2019 abductions and flexions but moves the girdle
(the head centre 6-7 mm RMS), which drops SLS's median r against the EMG from 0.194 to 0.128,
below OpenSim SO's 0.16 (docs/real_subject.md, residuals)."""
PLACEMENT_ITERATIONS = 6
"""Most solves of the placement's least squares (each an IK solve of the fit's frames)."""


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
        """Report lines: the factors, the ribcage, the placed markers, the residuals before
        and after."""
        rib = self.subject.ribcage
        return [
            f"subject fitted on {self.frames.size} frames ({self.evaluations} IK solves of them)",
            *(f"  {body:8s} " + " ".join(f"{f:.4f}" for f in factors)
              for body, factors in self.subject.segment_factors.items()),
            "  ribcage centre [mm] " + " ".join(f"{1e3 * v:.1f}" for v in rib.center)
            + ", semi-axes [mm] " + " ".join(f"{1e3 * v:.1f}" for v in rib.semi_axes),
            *(f"  {code} marker placed {1e3 * np.linalg.norm(p):.1f} mm from the landmark "
              f"({self.scaling.model.landmark_bodies[code]} frame [mm] "
              + " ".join(f"{1e3 * v:.1f}" for v in p) + ")"
              for code, p in self.subject.marker_points.items()),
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
    problem = _Problem(replace(model, muscles={}, obstacles={}), factors, sample, mapping,
                       weights)
    before = problem.evaluate(before_x)
    if before is None:
        raise InputFileError(f"{source}: the scaled generic model cannot place the scapula on "
                             "the ribcage in the frames of the fit")
    if problem.evaluate(start) is None:
        start = before_x  # the distance factors' model places it: start there
    # with GH estimated from the model's own scapula (no GH marker) the scapula's shape is not
    # seen apart from that estimate, which it would move at will: it keeps its distance factors
    free = np.ones(start.size, dtype=bool)
    free[1:4] = any("GH" in d for d in definitions.values())

    def full(x: np.ndarray) -> np.ndarray:
        out = np.array(start, dtype=float)
        out[free] = x
        return out

    solution = least_squares(lambda x: problem.residuals(full(x)), start[free],
                             jac=lambda x: problem.jacobian(full(x), free),
                             bounds=(lower[free], upper[free]), max_nfev=iterations,
                             ftol=FIT_TOLERANCE, x_scale=np.r_[0.1, np.full(3, 0.1),
                                                               np.full(3, 0.01),
                                                               np.full(3, 0.1)][free])
    fitted = full(solution.x)
    problem.marker_points = _placed_markers(problem, fitted, definitions)
    scaling = _scaling(model, factors, fitted, problem.marker_points)
    after = problem.evaluate(fitted)
    return SubjectFit(scaling, scaling.subject, _frame_indices(markers, frames),
                      dict(zip(before.result.markers, _rms(before))),
                      dict(zip(after.result.markers, _rms(after))), problem.solves)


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


def _placed_markers(problem: _Problem, x: np.ndarray,
                    definitions: Mapping[str, Mapping[str, float]]
                    ) -> dict[str, tuple[float, float, float]]:
    """The PLACED_MARKERS measured as themselves (a marker of that one landmark) placed on the
    model of x: offsets [m] from the landmark in its body frame that leave the smallest
    weighted residuals of Eq 4.6 on the fit's frames, the postures solved with them (a least
    squares over the offsets, its Jacobian the IK optimum's first-order move, from the mean
    of each measured marker in its bone's frame at the postures of the landmarks), each within
    MARKER_OFFSET_LIMIT_M of its landmark."""
    names = {code: name for name, d in definitions.items() for code in PLACED_MARKERS
             if dict(d) == {code: 1.0}}
    codes = list(names)
    found = problem.evaluate(x)
    if not codes or found is None:
        return {}
    skeleton, markers = found.solver.skeleton, found.result.markers
    start = np.concatenate([np.mean([skeleton.in_body_frame(q, code, t[None])[0] for q, t in
                                     zip(found.result.q,
                                         found.targets[:, markers.index(names[code])])],
                                    axis=0) for code in codes])
    bound = MARKER_OFFSET_LIMIT_M * 0.999

    def points(offsets: np.ndarray) -> dict[str, tuple[float, float, float]]:
        out = {}
        for code, offset in zip(codes, offsets.reshape(-1, 3)):
            norm = np.linalg.norm(offset)
            if norm > bound:
                offset = offset * (bound / norm)
            out[code] = tuple(float(v) for v in offset)
        return out

    def residuals(offsets: np.ndarray) -> np.ndarray:
        problem.marker_points = points(offsets)
        return problem.residuals(x)

    def jacobian(offsets: np.ndarray) -> np.ndarray:
        problem.marker_points = points(offsets)
        return problem.placement_jacobian(x, codes)

    start = np.clip(start, -bound + 1e-6, bound - 1e-6)
    solution = least_squares(residuals, start, jac=jacobian, bounds=(-bound, bound),
                             max_nfev=PLACEMENT_ITERATIONS, ftol=FIT_TOLERANCE, x_scale=0.01)
    problem.marker_points = points(solution.x)
    return problem.marker_points


def _scaling(model: ShoulderModel, factors: Mapping[str, np.ndarray], x: np.ndarray,
             marker_points: Mapping[str, tuple[float, float, float]] | None = None) -> Scaling:
    """The model of outer parameters x = [clavicle factor, scapula factors (3), ribcage centre
    shift (3) [m], semi-axis ratios (3)] with the skin markers at ``marker_points``."""
    fitted = {**factors, "clavicle": np.full(3, x[0]), "scapula": np.asarray(x[1:4])}
    segment_factors = {body: tuple(float(v) for v in f) for body, f in fitted.items()}
    generic = generic_subject(model)
    subject = Subject(generic.gender, generic.height_m, generic.weight_kg,
                      generic.shoulder_width_m, segment_factors=segment_factors,
                      ribcage=_ribcage(model, factors, x),
                      marker_points=marker_points or {}, source="the trial's subject fit")
    return scale_with_factors(model, segment_factors, subject, "fitted to a marker trial")


def _ribcage(model: ShoulderModel, factors: Mapping[str, np.ndarray], x: np.ndarray
             ) -> Ellipsoid:
    """The ribcage of outer parameters x: the thorax-scaled generic one moved by x[4:7] [m],
    its semi-axes times x[7:10]."""
    return Ellipsoid(model.ribcage.center * np.asarray(factors["thorax"]) + np.asarray(x[4:7]),
                     model.ribcage.semi_axes * np.asarray(x[7:10]))


def _rms(evaluation: Reconstruction) -> np.ndarray:
    """The rms residual [m] per marker of a solve of the fit's frames."""
    return np.sqrt(np.mean(evaluation.result.residuals**2, axis=0))


class _Problem:
    """The outer least squares over x (``_scaling``): residuals sqrt(w) (x(q*) - m) of Eq 4.6
    solved on the sample (each solve warm-started from the last one's postures), and their
    Jacobian without solving again: the change of the residuals and of Φ at the fixed optimum
    postures for each parameter by a forward difference of the model alone (a rescaled
    skeleton for the clavicle and scapula factors, the ribcage's two ellipsoids for the
    others), carried through the optimum's first-order move (``MultiSegmentIK.optimum_change``).
    """

    STEP = 1e-5
    """Forward-difference step of every parameter (factors, ratios; [m] for the shift)."""
    KINEMATIC = 4
    """The first parameters (clavicle, scapula factors) move the skeleton; the rest only the
    ribcage."""

    def __init__(self, model: ShoulderModel, factors: Mapping[str, np.ndarray],
                 sample: MarkerTrajectories, mapping: MarkerMapping | None,
                 weights: Mapping[str, float]):
        self.model, self.factors = model, factors
        self.sample = clean_markers(sample, mapping, None)  # once: every solve's markers
        self.mapping, self.weights = mapping, weights
        self.solves = 0
        self._marker_points: dict[str, tuple[float, float, float]] = {}
        self._last: tuple[np.ndarray, Reconstruction | None] | None = None
        self._size = 0
        self._like: Skeleton | None = None  # the last skeleton built: the next one copies it
        self._pose_codes: tuple[str, ...] | None = None

    @property
    def marker_points(self) -> dict[str, tuple[float, float, float]]:
        """The skin markers' points of every model solved (``_placed_markers``)."""
        return self._marker_points

    @marker_points.setter
    def marker_points(self, points: Mapping[str, tuple[float, float, float]]) -> None:
        if dict(points) == self._marker_points:
            return
        self._marker_points = dict(points)
        if self._last is not None:  # solve again, warm-started from the last postures
            self._last = (np.full_like(self._last[0], np.nan), self._last[1])

    def _model(self, x: np.ndarray) -> ShoulderModel:
        return _scaling(self.model, self.factors, x, self._marker_points).model

    def _prepared(self, skeleton: Skeleton) -> PreparedMarkers:
        """The sample in the skeleton's thorax frame (GH estimated only where not measured)."""
        return prepare_markers(self.sample, skeleton, mapping=self.mapping,
                               gh_estimator=None if "GH" in self.sample.trajectories.names
                               else "trial-model")

    def evaluate(self, x: np.ndarray) -> Reconstruction | None:
        """Eq 4.6 on the sample for the model of x; None when the scapula cannot reach the
        ribcage."""
        if self._last is not None and np.array_equal(self._last[0], x):
            return self._last[1]
        warm = self._last[1].result.q if self._last and self._last[1] else None
        self.solves += 1
        try:
            skeleton = Skeleton(self._model(x), like=self._like)
            self._like = skeleton
            prepared = self._prepared(skeleton)
            # the landmarks that place the thorax frame, unless a marker is estimated from
            # the model: then the targets depend on nothing else of it (``_targets``)
            self._pose_codes = None if prepared.estimated else tuple(
                {c for name in prepared.pose.markers for c in prepared.definitions[name]})
            found = reconstruct(prepared, skeleton, weights=self.weights, start=warm)
        except (SolverError, ValueError):
            found = None
        if found is not None:
            self._size = found.targets.size
        self._last = (np.array(x, dtype=float), found)
        return found

    def _targets(self, skeleton: Skeleton, found: Reconstruction) -> np.ndarray:
        """The sample's targets (thorax frame) for ``found``'s markers on ``skeleton``: those
        of ``found`` where the thorax frame's landmarks are the same (the clavicle and scapula
        factors leave them) and no marker was estimated from the model; else prepared anew."""
        base = found.solver.skeleton.model.landmarks
        if self._pose_codes is not None and all(
                np.array_equal(skeleton.model.landmarks[c], base[c]) for c in self._pose_codes):
            return found.targets
        return self._prepared(skeleton).thorax.subset(found.solver.markers).positions

    def _scale(self, solver: MultiSegmentIK) -> np.ndarray:
        return np.sqrt(np.repeat(solver.weights, 3))

    def residuals(self, x: np.ndarray) -> np.ndarray:
        found = self.evaluate(x)
        if found is None:
            return np.full(self._size, FAILED_RESIDUAL)
        scale = self._scale(found.solver)
        return np.concatenate([scale * found.solver.linearised(q, t)[0]
                               for q, t in zip(found.result.q, found.targets)])

    def jacobian(self, x: np.ndarray, columns: np.ndarray) -> np.ndarray:
        """The Jacobian's ``columns`` (a mask over x)."""
        found = self.evaluate(x)
        if found is None:  # not an accepted point: no direction from here
            return np.zeros((self._size, int(np.sum(columns))))
        solver, q, targets = found.solver, found.result.q, found.targets
        landmarks = solver.skeleton.model.landmarks
        moved_models = []
        for j in np.flatnonzero(columns):
            moved = np.array(x, dtype=float)
            moved[j] += self.STEP
            if j < self.KINEMATIC:
                skeleton = Skeleton(self._model(moved), like=solver.skeleton)
                other = solver.on(skeleton)
                shifted = self._targets(skeleton, found)
                moved_models.append([other.linearised(qi, ti) for qi, ti in zip(q, shifted)])
            else:
                rib = _ribcage(self.model, self.factors, moved)
                ellipsoids = tuple(rib.dilated(dilation_through(rib, landmarks[c]))
                                   for c in ("TS", "AI"))
                moved_models.append([solver.linearised(qi, ti, ellipsoids)
                                     for qi, ti in zip(q, targets)])
        return self._carried(found, moved_models)

    def placement_jacobian(self, x: np.ndarray, codes: Sequence[str]) -> np.ndarray:
        """The Jacobian over the skin-marker offsets of ``codes`` (three each, x y z in the
        landmark's body frame) at the model of x: the marker points moved, the targets not."""
        found = self.evaluate(x)
        if found is None:
            return np.zeros((self._size, 3 * len(codes)))
        solver, q, targets = found.solver, found.result.q, found.targets
        model = solver.skeleton.model
        moved_models = []
        for code in codes:
            for axis in range(3):
                offsets = {c: np.array(p) for c, p in model.marker_offsets.items()}
                offsets[code] = offsets.get(code, np.zeros(3)) + self.STEP * np.eye(3)[axis]
                other = solver.on(Skeleton(replace(model, marker_offsets=offsets),
                                           like=solver.skeleton))
                moved_models.append([other.linearised(qi, ti) for qi, ti in zip(q, targets)])
        return self._carried(found, moved_models)

    def _carried(self, found: Reconstruction, moved_models: Sequence[Sequence[tuple]]
                 ) -> np.ndarray:
        """The weighted residuals' change per parameter at the optimum postures of ``found``:
        ``moved_models`` holds per parameter the ``linearised`` terms of every frame with
        that parameter stepped by STEP, carried through ``MultiSegmentIK.optimum_change``."""
        solver, q, targets = found.solver, found.result.q, found.targets
        base = [solver.linearised(qi, ti) for qi, ti in zip(q, targets)]
        changes = [[tuple((u - v) / self.STEP for u, v in zip(moved[i], base[i]))
                    for moved in moved_models] for i in range(len(q))]
        scale = self._scale(solver)[:, None]
        return np.vstack([scale * solver.optimum_change(qi, ti, ci)
                          for qi, ti, ci in zip(q, targets, changes)])
