"""Marker trials to coordinates: the markers prepared for the multi-segment optimisation
(thorax pose, landmarks the markers do not measure estimated: GH by ``gh_centre``, TS and AI from
AC, AA, GH), then every frame solved by ``multisegment_ik.MultiSegmentIK`` (SPEC §4, Eq 4.6), with
the warnings a person should read.

Builds on ``multisegment_ik`` (the solver) and ``gh_centre`` (the GH estimators, which run the
solver themselves); nothing here is imported by either.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace

import numpy as np

from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.io.markers import (FilteredMarkers, MarkerMapping, MarkerTrajectories,
                                    lowpass_markers, marker_definitions, resolved_landmarks)
from shoulder_mj.kinematics.gh_centre import TrialGHEstimate, estimate_missing_gh
from shoulder_mj.kinematics.gh_estimation import (GHEstimate, SubjectGeometry,
                                                  estimate_gh_tracked_scapula, scapula_landmarks,
                                                  trial_humerus_distances)
from shoulder_mj.kinematics.motion import INDEPENDENT
from shoulder_mj.kinematics.multisegment_ik import (BOUND_TOLERANCE, DEFAULT_PRESCRIBED,
                                                    ESTIMATED_LANDMARKS, MARKER_RESIDUAL_WARNING,
                                                    SEEN_BY,
                                                    THORAX_LANDMARKS, THORAX_RESIDUAL_WARNING,
                                                    UNBOUNDED, GH_INDICES, IKResult, MultiSegmentIK,
                                                    ThoraxPose, humerothoracic_elevation,
                                                    thorax_pose)
from shoulder_mj.kinematics.rhythm import girdle_rhythm
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.names import COORDINATES, LANDMARKS


def estimated_landmarks(thorax: MarkerTrajectories, landmarks: Mapping[str, np.ndarray],
                        measured: set[str], pose: ThoraxPose, skeleton: Skeleton,
                        estimator: str | None = "trial-model",
                        humerus_distances: tuple[float, float] | None = None
                        ) -> tuple[dict[str, np.ndarray], np.ndarray | None,
                                   GHEstimate | TrialGHEstimate | None,
                                   tuple[float, float] | None]:
    """Whichever of GH, TS, AI no marker measures, from the ``landmarks`` the markers
    determine (thorax frame, on the time base of ``thorax``): GH by ``estimator``
    (``gh_centre.estimate_missing_gh``, choices.GH_ESTIMATORS; "trial-model" needs AC, AA,
    EM, EL, US, RS, with AC, AA, EM, EL only "per-frame" is used; without AC but with TS and AI
    measured, any estimator is ``estimate_gh_tracked_scapula`` of AA, TS, AI, EM, EL, its
    humerus circle at ``humerus_distances`` (GH-EM, GH-EL [m], the subject's) or, when None,
    at the trial's own (``trial_humerus_distances``)), then TS and AI from AC, AA, GH
    (``scapula_landmarks``). A measured GH, TS or AI is used as it is; GH is then also
    estimated, only to compare. What the markers cannot give is left out. Returns the added
    landmarks, GH estimated without any GH marker (n, 3) [m] (None when not estimated), the
    estimator's result (None for the tracked scapula) and the GH-EM, GH-EL distances the
    tracked-scapula estimate used (None when it did not run). This is the one call into the
    GH estimators."""
    added: dict[str, np.ndarray] = {}
    gh_estimate = estimate = used = None
    if estimator is None and "GH" not in measured:
        raise InvalidParameterError("GH is not measured: choose a GH estimator")
    if estimator is not None and {"AC", "AA", "EM", "EL"} <= landmarks.keys():

        if estimator == "trial-model" and not {"US", "RS"} <= landmarks.keys():
            estimator = "per-frame"
        codes = [c for c in LANDMARKS if c in landmarks and c not in ESTIMATED_LANDMARKS]
        if sum(c in landmarks for c in THORAX_LANDMARKS) < 3:  # thorax seen by combinations
            codes = [c for c in codes if c not in THORAX_LANDMARKS]
            fixed = {c: np.broadcast_to(skeleton.model.landmarks[c], (thorax.time.size, 3))
                     for c in THORAX_LANDMARKS}  # the fitted pose carries them to the lab
            landmarks = {**landmarks, **fixed}
            codes = [*THORAX_LANDMARKS, *codes]
        coded = MarkerTrajectories(tuple(codes), thorax.time,
                                   np.stack([landmarks[c] for c in codes], axis=1), thorax.rate)
        gh_estimate, estimate = estimate_missing_gh(
            replace(coded, positions=pose.to_lab(coded.positions)), coded, pose, skeleton,
            estimator)
    elif estimator is not None and {"TS", "AI"} <= measured \
            and {"AA", "EM", "EL"} <= landmarks.keys():
        tracked = [landmarks[c] for c in ("AA", "TS", "AI", "EM", "EL")]
        used = humerus_distances or trial_humerus_distances(*tracked, skeleton.model)
        gh_estimate = estimate_gh_tracked_scapula(*tracked, skeleton.model, used)
    gh = landmarks.get("GH") if "GH" in measured else gh_estimate
    if "GH" not in measured and gh is not None:
        added["GH"] = gh
    if gh is not None and {"AC", "AA"} <= landmarks.keys() and not {"TS", "AI"} <= measured:
        ts, ai = scapula_landmarks(landmarks["AC"], landmarks["AA"], gh,
                                   SubjectGeometry.from_model(skeleton.model))
        added.update({c: v for c, v in (("TS", ts), ("AI", ai)) if c not in measured})
    return added, gh_estimate, estimate, used


@dataclass(frozen=True, eq=False)
class PreparedMarkers:
    """Markers ready for Eq 4.6: ``thorax`` (thorax frame, completed with the estimated
    landmarks), ``lab`` (the same in the laboratory frame), the thorax pose, the low-pass
    cut-offs per marker of ``thorax`` and axis [Hz] (None when not filtered), GH estimated
    without any GH marker (n, 3) [m, thorax frame; also when GH is measured, to compare; None
    when not estimated] and the estimator's result (``estimated_landmarks``),
    ``definitions`` (marker -> landmark weights, for every marker of ``thorax``),
    ``landmarks``: the trajectories (n, 3) [m, thorax frame] of every landmark the markers
    determine or the estimation added, ``estimated``: the codes the estimation added, and
    ``humerus_distances``: the GH-EM, GH-EL distances [m] the tracked-scapula GH estimate used
    (None when it did not run)."""

    thorax: MarkerTrajectories
    lab: MarkerTrajectories
    pose: ThoraxPose
    cutoffs: np.ndarray | None
    gh_estimate: np.ndarray | None
    estimate: GHEstimate | TrialGHEstimate | None
    definitions: dict[str, dict[str, float]]
    landmarks: dict[str, np.ndarray]
    estimated: tuple[str, ...]
    humerus_distances: tuple[float, float] | None = None


def check_cutoff(cutoff: float | None | str) -> None:
    """The one check of the markers' low-pass cut-off, for `motion_from_markers` and
    `shoulder-mj ik --filter` alike: "auto", None or a positive frequency [Hz]."""
    if cutoff not in ("auto", None) and (isinstance(cutoff, (bool, str))
                                         or not (np.isfinite(cutoff) and cutoff > 0)):
        raise InvalidParameterError(f"cutoff {cutoff!r} (ik --filter): give 'auto', None "
                                    "('none') or a positive frequency [Hz]")


def clean_markers(markers: MarkerTrajectories, mapping: MarkerMapping | None = None,
                  cutoff: float | None | str = "auto", max_gap_frames: int = 10
                  ) -> FilteredMarkers:
    """The markers the model can match (landmark codes and ``mapping`` combinations; other
    labels are ignored), gaps of up to ``max_gap_frames`` filled (longer ones are an error
    naming marker and frames) and low-passed (``cutoff`` [Hz], "auto" = residual analysis per
    coordinate, None = no filter: cutoffs None); checked by ``check_cutoff``."""
    check_cutoff(cutoff)
    definitions = marker_definitions(markers.names, mapping)
    if not definitions:
        raise InputFileError(f"no marker is a landmark code ({', '.join(LANDMARKS)}) or a "
                             f"combination of the mapping; found {', '.join(markers.names)}")
    markers = markers.subset(tuple(definitions))
    if any(markers.gaps().values()):
        markers = markers.fill_gaps(max_gap_frames)
    if cutoff is None:
        return FilteredMarkers(markers, None)
    return lowpass_markers(markers, None if cutoff == "auto" else float(cutoff))


def prepare_markers(markers: MarkerTrajectories | FilteredMarkers, skeleton: Skeleton, *,
                    mapping: MarkerMapping | None = None, cutoff: float | None | str = "auto",
                    max_gap_frames: int = 10, gh_estimator: str | None = "trial-model",
                    humerus_distances: tuple[float, float] | None = None) -> PreparedMarkers:
    """The markers ``clean_markers`` keeps, gap-filled and low-passed (``cutoff``,
    ``max_gap_frames``; markers it already cleaned, a FilteredMarkers, are taken as they are:
    one residual analysis per trial), carried into the thorax frame, and whichever of GH, TS,
    AI is missing estimated where the markers allow, GH by ``gh_estimator``
    (``estimated_landmarks``, with the subject's ``humerus_distances`` [m] when given; SPEC §4).
    """
    if not isinstance(markers, FilteredMarkers):
        markers = clean_markers(markers, mapping, cutoff, max_gap_frames)
    markers, cutoffs = markers.trajectories, markers.cutoffs
    definitions = marker_definitions(markers.names, mapping)
    pose = thorax_pose(markers, skeleton, definitions)
    thorax = replace(markers, positions=pose.to_thorax(markers.positions))
    landmarks = resolved_landmarks(thorax, definitions)
    added, gh_estimate, estimate, used = estimated_landmarks(
        thorax, landmarks, {c for d in definitions.values() for c in d}, pose, skeleton,
        gh_estimator, humerus_distances)
    if added:
        thorax = replace(thorax, names=thorax.names + tuple(added), positions=np.concatenate(
            [thorax.positions, np.stack(list(added.values()), axis=1)], axis=1))
        definitions = {**definitions, **{c: {c: 1.0} for c in added}}
        landmarks = {**landmarks, **added}
    lab = replace(thorax, positions=pose.to_lab(thorax.positions))
    return PreparedMarkers(thorax, lab, pose, cutoffs, gh_estimate, estimate, definitions,
                           landmarks, tuple(added), used)


@dataclass(frozen=True, eq=False)
class Reconstruction:
    """Eq 4.6 over a trial: the IK result; when asked for, ±1σ coordinate bands (n, 11) [rad]
    (Eq 4.8, without the prior); ``held``: coordinates no marker sees and the value [rad] they
    were held at; ``prior_weight`` [m²/rad²] of the rhythm prior (0: none); the ``solver``
    of the last solve and its ``targets`` (n, k, 3) [m, thorax frame]."""

    result: IKResult
    bands: np.ndarray | None
    held: dict[str, float]
    prior_weight: float
    solver: MultiSegmentIK
    targets: np.ndarray


def reconstruct(prepared: PreparedMarkers, skeleton: Skeleton, *,
                weights: Mapping[str, float] | None = None,
                clavicle_axial_rotation: np.ndarray | None = None,
                hold: Mapping[str, float] | None = None,
                scapula_prior: float = 0.0,
                sensitivity_sigma: float | None = None,
                start: np.ndarray | None = None,
                progress: Callable[[int, int], None] | None = None) -> Reconstruction:
    """Eq 4.6 over every frame of prepared markers, sc_axial_rotation held at
    ``clavicle_axial_rotation`` (n,) [rad] (default 0, or the rhythm's with the prior),
    coordinates no marker sees (SEEN_BY)
    held at ``hold`` [rad] (default 0); with ``scapula_prior`` λ > 0 [m²/rad²] the girdle is
    pulled towards the rhythm at the measured humerothoracic elevation (λ |q - q_rhythm|² on
    sc_elevation, sc_protraction, ac_upward_rotation; without GH and epicondyle markers, the
    elevation of a first solve without the prior), for a poorly observed scapula; with
    ``sensitivity_sigma`` [m], the bands for that marker uncertainty; ``start``: the warm start
    of ``MultiSegmentIK.solve`` (default rest). A landmark the markers lack and
    ``prepare_markers`` estimated (GH) is matched to the landmark itself, not to the subject's
    skin-marker point (``marker_offsets``)."""
    if sensitivity_sigma is not None and not (np.isfinite(sensitivity_sigma)
                                              and sensitivity_sigma > 0):
        raise InvalidParameterError(f"sensitivity sigma must be positive, got "
                                    f"{sensitivity_sigma} m")
    hold = dict(hold or {})
    for name in hold:
        if name not in SEEN_BY:
            raise InvalidParameterError(f"cannot hold {name!r}; coordinates held when no "
                                        f"marker sees them: {', '.join(SEEN_BY)}")
    markers = {m: d for m, d in prepared.definitions.items()
               if not set(d) <= set(THORAX_LANDMARKS)}
    if not markers:
        raise InputFileError("no marker on the clavicle, scapula or arm: nothing to reconstruct")
    seen = {c for d in markers.values() for c, w in d.items() if w != 0}
    held = {c: float(hold.get(c, 0.0)) for c, codes in SEEN_BY.items() if not seen & set(codes)}
    n = prepared.thorax.time.size
    prescribed = (*DEFAULT_PRESCRIBED, *held)
    targets = prepared.thorax.subset(tuple(markers)).positions
    offsets = skeleton.model.marker_offsets
    if set(offsets) & set(prepared.estimated):  # an estimate is the bone's point, no skin's
        skeleton = Skeleton(replace(skeleton.model, marker_offsets={
            code: p for code, p in offsets.items() if code not in prepared.estimated}))

    def solve(clavicle: np.ndarray | None, prior: np.ndarray | None,
              prior_weight: float) -> tuple[MultiSegmentIK, IKResult]:
        ik = MultiSegmentIK(skeleton, markers, weights, prescribed, prior_weight=prior_weight)
        values = np.column_stack([np.zeros(n) if clavicle is None else clavicle,
                                  *(np.full(n, v) for v in held.values())])
        return ik, ik.solve(prepared.thorax.time, targets, prescribed_values=values, start=start,
                            prior=prior, progress=progress)

    clavicle = None if clavicle_axial_rotation is None \
        else np.asarray(clavicle_axial_rotation, dtype=float)
    prior = None
    if scapula_prior:
        if {"GH", "EM", "EL"} <= prepared.landmarks.keys():
            elevation = humerothoracic_elevation(prepared.landmarks, skeleton)
        else:  # the elevation of a first solve without the prior
            first = solve(clavicle, None, 0.0)[1]
            elevation = humerothoracic_elevation(
                {c: np.array([skeleton.landmark_positions(q, (c,))[c] for q in first.q])
                 for c in ("GH", "EM", "EL")}, skeleton)
        prior = np.full((n, len(COORDINATES)), np.nan)
        rhythm = girdle_rhythm(skeleton, elevation)
        for name in ("sc_elevation", "sc_protraction", "ac_upward_rotation"):
            prior[:, COORDINATES.index(name)] = rhythm[:, INDEPENDENT.index(name)]
        if clavicle is None:  # the prior's girdle has the rhythm's axial turn
            clavicle = rhythm[:, INDEPENDENT.index("sc_axial_rotation")]
    ik, result = solve(clavicle, prior, scapula_prior)
    bands = None if sensitivity_sigma is None else ik.bands(result, targets, sensitivity_sigma)
    return Reconstruction(result, bands, held, float(scapula_prior), ik, targets)


def triangle_frames(aa: np.ndarray, ts: np.ndarray, ai: np.ndarray) -> np.ndarray:
    """Orientation (n, 3, 3) of the AA-TS-AI triangle (columns x: TS→AA, y, z: the normal
    (AA - TS) × (AI - TS)), from trajectories (n, 3) of its corners."""
    x = aa - ts
    z = np.cross(x, ai - ts)
    x = x / np.linalg.norm(x, axis=1, keepdims=True)
    z = z / np.linalg.norm(z, axis=1, keepdims=True)
    return np.stack([x, np.cross(z, x), z], axis=2)


def scapula_turn_error(skeleton: Skeleton, q: np.ndarray,
                       measured: Mapping[str, np.ndarray]) -> np.ndarray:
    """Angle [rad] per frame between the model's AA-TS-AI triangle (its marker points,
    ``Skeleton.marker_positions``) at postures q (n, 11) and
    the measured one (``measured``: AA, TS, AI trajectories (n, 3), thorax frame), the rotation
    angle of R_modelᵀ R_measured (``triangle_frames``)."""
    corners = [np.array([skeleton.marker_positions(qi, (c,))[c] for qi in q])
               for c in ("AA", "TS", "AI")]
    relative = np.einsum("nji,njk->nik", triangle_frames(*corners),
                         triangle_frames(*(measured[c] for c in ("AA", "TS", "AI"))))
    cosine = (np.trace(relative, axis1=1, axis2=2) - 1.0) / 2.0
    return np.arccos(np.clip(cosine, -1.0, 1.0))


def reconstruction_warnings(prepared: PreparedMarkers, reconstruction: Reconstruction,
                            skeleton: Skeleton) -> list[str]:
    """One line per problem worth a look: frames that did not converge (with their rms
    residual), thorax markers off the rigid fit by more than THORAX_RESIDUAL_WARNING, markers
    off the model by more than MARKER_RESIDUAL_WARNING, coordinates at a bound of their range."""
    result = reconstruction.result
    time = result.time
    lines = []
    for i in np.nonzero(~result.converged)[0]:
        rms = np.sqrt(np.mean(result.residuals[i] ** 2))
        lines.append(f"frame {i} (t = {time[i]:.4g} s): not converged in {result.iterations[i]} "
                     f"iterations; kept the best feasible iterate (rms residual "
                     f"{1e3 * rms:.1f} mm)")
    for kind, names, residuals, limit in (
            ("thorax marker", prepared.pose.markers, prepared.pose.residuals,
             THORAX_RESIDUAL_WARNING),
            ("marker", result.markers, result.residuals, MARKER_RESIDUAL_WARNING)):
        for j, name in enumerate(names):
            over = np.nonzero(residuals[:, j] > limit)[0]
            if over.size:
                lines.append(f"{kind} {name}: residual above {1e3 * limit:g} mm in {over.size} "
                             f"of {time.size} frames (max {1e3 * residuals[:, j].max():.1f} mm, "
                             f"first at frame {over[0]})")
    elevated = np.abs(result.q[:, GH_INDICES[1]]) > np.radians(10.0)
    for j, coordinate in enumerate(skeleton.model.coordinates):
        if coordinate.name in result.prescribed:
            continue
        # GH plane and axial rotation are undefined near zero elevation: judged above 10°
        counted = (elevated if j in (GH_INDICES[0], GH_INDICES[2])
                   else np.ones(time.size, dtype=bool))
        for side, bound in (("lower", coordinate.range[0]), ("upper", coordinate.range[1])):
            sign = -1.0 if side == "lower" else 1.0
            at = np.nonzero(counted & (sign * (result.q[:, j] - bound) > -BOUND_TOLERANCE))[0]
            if at.size:
                where = "at" if coordinate.name not in UNBOUNDED else "beyond"
                lines.append(f"{coordinate.name} {where} its {side} bound "
                             f"{np.degrees(bound):.0f}° in {at.size} of {time.size} frames "
                             f"(first at frame {at[0]}, extreme "
                             f"{np.degrees(sign * np.max(sign * result.q[:, j])):.1f}°)")
    return lines
