"""Subject-specific scaling of the generic model (SPEC §3, thesis section 2.2.4).

Every quantity of the scaled model is the generic model's, carried over by a per-body affine map
of the thorax frame (`BodyScaling`: Eq 2.13, or one factor per segment from a static marker
trial), by the ratio of the Table 2.1 / Eq 2.17 predictions for the subject and for the generic
subject, or by the change those predictions make. So the generic subject reproduces the generic
model exactly, and a scaled model can be scaled again. docs/scaling.md states each rule.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from shoulder_mj.errors import InputFileError, SolverError
from shoulder_mj.io.markers import (MarkerTrajectories, marker_definitions, read_markers,
                                    resolved_landmarks)
from shoulder_mj.model.definition import (PARENT, Ellipsoid, Glenoid, MuscleGroup, Obstacle,
                                          PathItem, Region, Segment, ShoulderModel,
                                          dilation_through, load_model)
from shoulder_mj.model.files import MODEL_FORMATS, write_model_files
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.model.subject import Subject, generic_subject

# Table 2.1 (SPEC §3): mass fractions of body mass, long-bone length fractions of height, radii
# of gyration (transverse, longitudinal) as fractions of the segment length.
MASS_FRACTION: dict[str, dict[str, float]] = {
    "male": {"clavicle": 0.0018, "scapula": 0.0082, "humerus": 0.024,
             "ulna": 0.62 * 0.017, "radius": 0.38 * 0.017},
    "female": {"clavicle": 0.0018, "scapula": 0.0082, "humerus": 0.022,
               "ulna": 0.62 * 0.013, "radius": 0.38 * 0.013},
}
LENGTH_FRACTION: dict[str, dict[str, float]] = {
    "male": {"humerus": 27 / 177, "ulna": 28.3 / 177, "radius": 28.3 / 177},
    "female": {"humerus": 24.3 / 161, "ulna": 24.7 / 161, "radius": 24.7 / 161},
}
GYRATION: dict[str, dict[str, tuple[float, float]]] = {
    "male": {"humerus": (0.315, 0.14), "ulna": (0.275, 0.11), "radius": (0.275, 0.11)},
    "female": {"humerus": (0.33, 0.17), "ulna": (0.255, 0.14), "radius": (0.255, 0.14)},
}
LONG_BONE_AXIS: dict[str, tuple[str, str]] = {
    "humerus": ("GH", "HU"), "ulna": ("HU", "US"), "radius": ("EL", "RS")}
# Eq 2.17: r_m = c0 + c1 BMI + c2 BMI²
MUSCLE_PERCENTAGE: dict[str, tuple[float, float, float]] = {
    "male": (1.09, -0.0149, 0.00009), "female": (1.08, -0.0203, 0.000156)}

BODY_ORIGIN: dict[str, str] = {"clavicle": "SC", "scapula": "AC", "humerus": "GH",
                               "ulna": "HU", "radius": "EL"}
# The points fixed in each segment (its landmarks and the joint centres it shares): the
# distance between two markers whose landmark combinations lie in one segment's points does not
# depend on the posture, so it gives that segment's scale (SPEC §1; HU is the EM-EL midpoint).
SEGMENT_POINTS: dict[str, tuple[str, ...]] = {
    "thorax": ("IJ", "PX", "C7", "T8", "SC"),
    "clavicle": ("SC", "AC"),
    "scapula": ("AC", "AA", "TS", "AI", "GH"),
    "humerus": ("GH", "EM", "EL", "HU"),
    "ulna": ("HU", "US"),
    "radius": ("EL", "RS"),
}
MIN_PAIR_DISTANCE = 0.02
"""[m] marker pairs closer than this in the model are not used for scaling."""
GLENOID_POINTS: tuple[str, ...] = ("GC", "IG", "SG", "PG", "AG")  # rotated about GH


SUMMARY_FILE = "subject_summary.json"
"""The scaling summary `Scaling.save` writes beside the model files."""


@dataclass(frozen=True)
class BodyScaling:
    """The map p' = factors ⊙ p + offset of the points of one body (thorax frame, reference
    posture): Eq 2.13 is factors = diag(S), offset 0 for every body."""

    factors: np.ndarray  # (3,)
    offset: np.ndarray  # (3,) [m]

    def point(self, p: np.ndarray) -> np.ndarray:
        """Map one point (3,) or many (n, 3)."""
        return np.asarray(p) * self.factors + self.offset

    def direction(self, axis: np.ndarray) -> tuple[np.ndarray, float]:
        """Image of a unit direction a: S a / stretch and the stretch |S a| / |a|."""
        image = axis * self.factors
        stretch = float(np.linalg.norm(image) / np.linalg.norm(axis))
        return image / stretch, stretch

    @property
    def volume_ratio(self) -> float:
        return float(np.prod(self.factors))

    def sphere_radius(self, radius: float) -> float:
        """Equal-volume rule: r (det S)^(1/3)."""
        return radius * math.cbrt(self.volume_ratio)

    def cylinder_radius(self, radius: float, axis: np.ndarray) -> float:
        """Equal cross-section rule: the image's cross-section normal to S a has area
        π r² det S / |S a|; r' = r sqrt(det S / |S a|) (geometric mean of the two entries
        orthogonal to an axis along a coordinate axis)."""
        return radius * math.sqrt(self.volume_ratio / self.direction(axis)[1])


@dataclass(frozen=True)
class GlenoidAngles:
    """Glenoid inclination α_GI and version α_GV [rad] in the Eq 2.15 scapula frame (x, y, z):
    α_GI is the angle from z to IG→SG in the x-z plane, positive about +y; α_GV the angle
    from y to PG→AG in the x-y plane, positive about +z (so Eq 2.16's turns by Δ add Δ)."""

    inclination: float
    version: float


@dataclass(frozen=True)
class Scaling:
    """A scaled model and how it was made (SPEC §3)."""

    model: ShoulderModel
    subject: Subject
    method: str
    body_scalings: dict[str, BodyScaling]
    muscle_percentage: float  # r_m of the subject (Eq 2.17)
    generic_muscle_percentage: float
    generic_glenoid: GlenoidAngles
    glenoid: GlenoidAngles
    glenoid_rotation: tuple[float, float]  # applied about ŷ_s, then ẑ_s [rad]

    def save(self, directory: str | Path, strings: dict[str, int] | int | None = None,
             formats: tuple[str, ...] = MODEL_FORMATS) -> dict[str, Path]:
        """The scaled model's URDF and/or MJCF files (`formats`, strings per muscle group, None:
        the data file's) and SUMMARY_FILE; returns their paths. `shoulder-mj scale` writes the
        same through `shoulder_mj.export_model`, which adds the OpenSim format."""
        out = Path(directory)
        paths = write_model_files(self.model, out, strings, formats)
        paths[SUMMARY_FILE] = write_summary(self, out / SUMMARY_FILE)
        return paths


def model_of(model: ShoulderModel | Scaling) -> ShoulderModel:
    """The model itself, or the scaled model of a `Scaling` (the API takes either)."""
    return model.model if isinstance(model, Scaling) else model


def skeleton_of(model: Skeleton | ShoulderModel | Scaling | None) -> Skeleton:
    """A skeleton as given, or built for a model or a scaling (None: the generic model)."""
    if isinstance(model, Skeleton):
        return model
    return Skeleton(load_model() if model is None else model_of(model))


# ---------------------------------------------------------------------------------------------
# regressions


def segment_masses(gender: str, weight_kg: float) -> dict[str, float]:
    """Table 2.1 segment masses [kg]; the hand is in the radius."""
    return {body: fraction * weight_kg for body, fraction in MASS_FRACTION[gender].items()}


def long_bone_lengths(gender: str, height_m: float) -> dict[str, float]:
    """Table 2.1 humerus, ulna and radius lengths [m]."""
    return {body: fraction * height_m for body, fraction in LENGTH_FRACTION[gender].items()}


def muscle_percentage(gender: str, bmi: float) -> float:
    """Body muscle fraction r_m from the BMI [kg/m²] (Eq 2.17)."""
    c0, c1, c2 = MUSCLE_PERCENTAGE[gender]
    return c0 + c1 * bmi + c2 * bmi**2


def rod_inertia(mass: float, length: float, gyration: tuple[float, float],
                axis: np.ndarray) -> np.ndarray:
    """Table 2.1 inertia about the centre of mass, thorax axes: I_t (1 - a aᵀ) + I_l a aᵀ with
    I = (k l)² m for the transverse and longitudinal radii of gyration k."""
    transverse, longitudinal = ((k * length) ** 2 * mass for k in gyration)
    a = axis / np.linalg.norm(axis)
    along = np.outer(a, a)
    return transverse * (np.eye(3) - along) + longitudinal * along


def long_bone_inertias(landmarks: dict[str, np.ndarray], masses: dict[str, float], gender: str,
                       height_m: float) -> dict[str, np.ndarray]:
    """Table 2.1 tensors of humerus (GH→HU), ulna (HU→US) and radius (EL→RS), thorax axes."""
    lengths = long_bone_lengths(gender, height_m)
    return {body: rod_inertia(masses[body], lengths[body], GYRATION[gender][body],
                              landmarks[b] - landmarks[a])
            for body, (a, b) in LONG_BONE_AXIS.items()}


def _second_moment_inertia(inertia: np.ndarray, mass_ratio: float,
                           scaling: BodyScaling) -> np.ndarray:
    """Mesh-derived inertia under p -> S p with the mass times `mass_ratio`: the second moments
    J = ½ tr(I) 1 - I become μ S J S, I' = μ (I + tr(ΔJ) 1 - ΔJ) with ΔJ = S J S - J."""
    second = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    change = np.outer(scaling.factors, scaling.factors) * second - second
    return mass_ratio * (inertia + np.trace(change) * np.eye(3) - change)


# ---------------------------------------------------------------------------------------------
# skeletal morphology (Eq 2.13, or per segment from a static trial)


def anthropometric_scalings(model: ShoulderModel, subject: Subject) -> dict[str, BodyScaling]:
    """Eq 2.13: S = diag(l_W / l_Wg, l_W / l_Wg, l_H / l_Hg) for every body (z vertical)."""
    width = subject.shoulder_width_m / model.subject["shoulder_width_m"]
    height = subject.height_m / model.subject["height_m"]
    same = BodyScaling(np.array([width, width, height]), np.zeros(3))
    return dict.fromkeys(("thorax", *PARENT), same)


ANISOTROPY_CONDITION = 10.0
"""Per-axis factors are estimated only where the squared model distance components of a
segment's pairs form a matrix of condition number below this (all three axes seen)..."""
ANISOTROPY_SPREAD = 0.1
"""... and only when every per-axis factor lies within this fraction of the single factor
(artefacts make a badly conditioned per-axis fit wander far)."""


@dataclass(frozen=True)
class SegmentFactors:
    """Scale factors (3,) of one segment along the thorax axes, and how they were found."""

    factors: np.ndarray
    basis: str


def marker_scale_factors(model: ShoulderModel, markers: MarkerTrajectories,
                         definitions: Mapping[str, Mapping[str, float]]
                         ) -> dict[str, SegmentFactors]:
    """Per-segment factors from the distances between markers whose landmark combinations
    (``definitions``, e.g. ``markers.marker_definitions``) lie in one segment (SEGMENT_POINTS;
    each distance the median over frames, NaN skipped: robust to artefacts). Per axis where
    the pairs see all three: |S d|² = Σ_i s_i² d_i² for the model vector d of each pair is linear
    in s_i², solved by least squares, kept when the system's condition is below
    ANISOTROPY_CONDITION and every s_i within ANISOTROPY_SPREAD of the single factor; otherwise
    one factor, Σ measured / Σ model. A segment no pair fixes takes its parent's factors (the
    thorax's for the clavicle), and says so."""
    names = [m for m in definitions if m in markers.names]
    tracks = {m: markers.marker(m) for m in names}
    definitions = dict(definitions)
    resolved = resolved_landmarks(markers, definitions)
    if "HU" not in names and {"EM", "EL"} <= resolved.keys():  # HU: the epicondyles' midpoint
        names.append("HU")
        tracks["HU"], definitions["HU"] = 0.5 * (resolved["EM"] + resolved["EL"]), {"HU": 1.0}

    def model_point(name: str) -> np.ndarray:
        return sum(w * model.landmarks[c] for c, w in definitions[name].items()) + np.zeros(3)

    out: dict[str, SegmentFactors] = {}
    for body in ("thorax", *PARENT):
        inside = [m for m in names if set(definitions[m]) <= set(SEGMENT_POINTS[body])]
        measured, vectors, used = [], [], []
        for i, a in enumerate(inside):
            for b in inside[i + 1:]:
                vector = model_point(a) - model_point(b)
                distance = np.linalg.norm(tracks[a] - tracks[b], axis=1)
                if np.linalg.norm(vector) >= MIN_PAIR_DISTANCE and np.any(np.isfinite(distance)):
                    measured.append(float(np.nanmedian(distance)))
                    vectors.append(vector)
                    used.append(f"{a}-{b}")
        if not measured:
            if body == "thorax":
                raise InputFileError("no marker pair fixes the thorax scale: it needs two "
                                     "markers on " + ", ".join(SEGMENT_POINTS["thorax"]))
            parent = PARENT[body]
            out[body] = SegmentFactors(out[parent].factors.copy(), f"{parent}'s (no two "
                                       f"markers on {', '.join(SEGMENT_POINTS[body])})")
            continue
        factors, per_axis = distance_factors(np.array(measured), np.array(vectors))
        out[body] = SegmentFactors(factors, ("per axis" if per_axis else "one factor")
                                   + " from " + ", ".join(used))
    return out


def distance_factors(lengths: np.ndarray, vectors: np.ndarray) -> tuple[np.ndarray, bool]:
    """Factors (3,) along the axes that carry the model vectors (k, 3) of k point pairs to
    their measured lengths (k,) [m] (``marker_scale_factors``' rule): per axis when k ≥ 3 and
    the system is well conditioned and close to one factor, else one factor Σ measured /
    Σ model; and whether they are per axis."""
    squares = vectors**2
    factor = lengths.sum() / np.sqrt(squares.sum(axis=1)).sum()
    if len(lengths) >= 3 and np.linalg.cond(squares) < ANISOTROPY_CONDITION:
        solution = np.sqrt(np.clip(np.linalg.lstsq(squares, lengths**2, rcond=None)[0],
                                   0.0, None))
        if np.all(np.abs(solution / factor - 1.0) < ANISOTROPY_SPREAD):
            return solution, True
    return np.full(3, factor), False


def chained_scalings(model: ShoulderModel, factors: Mapping[str, float | np.ndarray]
                     ) -> dict[str, BodyScaling]:
    """Factor s_b per body (one, or one per thorax axis) about its origin: p' = o_b' +
    s_b ⊙ (p - o_b) (thorax about IJ = 0). The origin moves with the body its landmark is on (HU,
    EL: the humerus), or with the parent when it is the body's own landmark (SC, AC, GH), so the
    frames stay on the landmarks."""
    def per_axis(body: str) -> np.ndarray:
        return np.broadcast_to(np.asarray(factors[body], dtype=float), (3,)).copy()

    scalings = {"thorax": BodyScaling(per_axis("thorax"), np.zeros(3))}
    for body, parent in PARENT.items():
        code = BODY_ORIGIN[body]
        owner = model.landmark_bodies[code]
        origin = model.landmarks[code]
        moved = scalings[parent if owner == body else owner].point(origin)
        scalings[body] = BodyScaling(per_axis(body), moved - per_axis(body) * origin)
    return scalings


# ---------------------------------------------------------------------------------------------
# glenoid (Eq 2.15-2.16)


def scapula_frame(landmarks: dict[str, np.ndarray]) -> np.ndarray:
    """Eq 2.15 axes (columns), origin SN: y = (SN - AI) × (SN - TS), z = (SN - TS) × y,
    x = y × z, normalised."""
    sn, ai, ts = landmarks["SN"], landmarks["AI"], landmarks["TS"]
    y = np.cross(sn - ai, sn - ts)
    y /= np.linalg.norm(y)
    z = np.cross(sn - ts, y)
    z /= np.linalg.norm(z)
    return np.column_stack([np.cross(y, z), y, z])


def _angles_of(superior: np.ndarray, anterior: np.ndarray) -> np.ndarray:
    """[α_GI, α_GV] of IG→SG and PG→AG given in the scapula frame."""
    return np.array([math.atan2(superior[0], superior[2]),
                     math.atan2(-anterior[0], anterior[1])])


def glenoid_angles(landmarks: dict[str, np.ndarray]) -> GlenoidAngles:
    """α_GI and α_GV of a landmark set [rad] (Eq 2.15; sign convention in GlenoidAngles)."""
    frame = scapula_frame(landmarks)
    return GlenoidAngles(*_angles_of(frame.T @ (landmarks["SG"] - landmarks["IG"]),
                                     frame.T @ (landmarks["AG"] - landmarks["PG"])))


def rotation_increment(axis: np.ndarray, angle: float) -> np.ndarray:
    """R - 1 of the rotation by `angle` about the unit `axis` (Eq 2.16, Rodrigues:
    n nᵀ + cos Δ (1 - n nᵀ) + sin Δ [n]× = 1 + sin Δ [n]× + (1 - cos Δ) [n]×²)."""
    cross = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                      [-axis[1], axis[0], 0.0]])
    return math.sin(angle) * cross + (1.0 - math.cos(angle)) * cross @ cross


def _glenoid_rotation_increment(angles: np.ndarray) -> np.ndarray:
    """R_z(θ_v) R_y(θ_i) - 1 in the scapula frame (first about ŷ_s, then about ẑ_s)."""
    about_y = rotation_increment(np.array([0.0, 1.0, 0.0]), angles[0])
    about_z = rotation_increment(np.array([0.0, 0.0, 1.0]), angles[1])
    return about_y + about_z + about_z @ about_y


def glenoid_rotation(landmarks: dict[str, np.ndarray], target: GlenoidAngles,
                     tolerance: float = 1e-14) -> np.ndarray:
    """Angles [θ_i, θ_v] of Eq 2.16's rotations about ŷ_s then ẑ_s that give the glenoid the
    `target` angles exactly. The rotation about ẑ_s also tilts IG→SG out of its x-z projection,
    so Δ = α - α_g is only the first Newton step; Newton (finite-difference Jacobian) ends it."""
    frame = scapula_frame(landmarks)
    superior = frame.T @ (landmarks["SG"] - landmarks["IG"])
    anterior = frame.T @ (landmarks["AG"] - landmarks["PG"])
    wanted = np.array([target.inclination, target.version])

    def residual(theta: np.ndarray) -> np.ndarray:
        rotation = np.eye(3) + _glenoid_rotation_increment(theta)
        error = _angles_of(rotation @ superior, rotation @ anterior) - wanted
        return (error + np.pi) % (2 * np.pi) - np.pi

    theta, step = np.zeros(2), 1e-6
    for _ in range(20):
        error = residual(theta)
        if np.max(np.abs(error)) <= tolerance:
            return theta
        jacobian = np.column_stack([(residual(theta + step * e) - residual(theta - step * e))
                                    / (2 * step) for e in np.eye(2)])
        theta = theta - np.linalg.solve(jacobian, error)
    raise SolverError(f"glenoid rotation to inclination {math.degrees(target.inclination):.3f}°"
                      f", version {math.degrees(target.version):.3f}° did not converge: "
                      f"residual {np.degrees(residual(theta))} deg at {np.degrees(theta)} deg")


def _rotate_glenoid(landmarks: dict[str, np.ndarray], theta: np.ndarray) -> dict[str, np.ndarray]:
    """GC, IG, SG, PG, AG rotated rigidly about GH (the humeral head centre stays, so the fossa
    keeps its distance to the head) by the scapula-frame rotation `theta`."""
    frame = scapula_frame(landmarks)
    increment = frame @ _glenoid_rotation_increment(theta) @ frame.T
    out = dict(landmarks)
    for code in GLENOID_POINTS:
        out[code] = landmarks[code] + increment @ (landmarks[code] - landmarks["GH"])
    return out


# ---------------------------------------------------------------------------------------------
# the scaled model


def scale(model: ShoulderModel, subject: Subject) -> Scaling:
    """Scale `model` (its `subject` table is the generic subject) to `subject` (SPEC §3)."""
    if subject.segment_factors:
        return scale_with_factors(model, subject.segment_factors, subject,
                                  f"the segment factors of {subject.source or 'the subject'}")
    if subject.static_trial is not None:
        markers = read_markers(subject.static_trial)
        return scale_to_markers(model, markers, marker_definitions(markers.names), subject,
                                f"the static trial {subject.static_trial}")
    return _scaled(model, subject, anthropometric_scalings(model, subject),
                   "anthropometric S = diag(l_W/l_Wg, l_W/l_Wg, l_H/l_Hg) (Eq 2.13)")


def scale_to_markers(model: ShoulderModel, markers: MarkerTrajectories,
                     definitions: Mapping[str, Mapping[str, float]],
                     subject: Subject | None = None, source: str = "markers") -> Scaling:
    """Scale `model` with per-segment factors from marker distances (``marker_scale_factors``);
    masses, inertias and muscle strengths follow `subject` (default: the generic subject)."""
    try:
        factors = marker_scale_factors(model, markers, definitions)
    except InputFileError as exc:
        raise InputFileError(f"{source}: {exc}") from None
    method = f"per-segment factors from {source}: " + "; ".join(
        f"{body} {f.basis}" for body, f in factors.items())
    return scale_with_factors(model, {b: f.factors for b, f in factors.items()}, subject,
                              method)


def scale_with_factors(model: ShoulderModel, factors: Mapping[str, float | np.ndarray],
                       subject: Subject | None = None, method: str = "given factors"
                       ) -> Scaling:
    """Scale `model` by per-segment factors (body -> one factor or three, thorax axes;
    ``chained_scalings``); masses, inertias and muscle strengths follow `subject` (default:
    the generic subject)."""
    return _scaled(model, generic_subject(model) if subject is None else subject,
                   chained_scalings(model, factors), method)


def _scaled(model: ShoulderModel, subject: Subject, scalings: dict[str, BodyScaling],
            method: str) -> Scaling:
    generic = model.subject
    rm = muscle_percentage(subject.gender, subject.bmi)
    rm_generic = muscle_percentage(generic["gender"],
                                   generic["weight_kg"] / generic["height_m"] ** 2)

    landmarks = {code: scalings[model.landmark_bodies[code]].point(p)
                 for code, p in model.landmarks.items()}
    before = glenoid_angles(model.landmarks)
    target = GlenoidAngles(
        before.inclination if subject.glenoid_inclination is None
        else subject.glenoid_inclination,
        before.version if subject.glenoid_version is None else subject.glenoid_version)
    theta = glenoid_rotation(landmarks, target)
    landmarks = _rotate_glenoid(landmarks, theta)

    scaled = replace(
        model,
        source=f"{model.source} scaled to {subject.source or 'a subject'}",
        subject={"gender": subject.gender, "height_m": subject.height_m,
                 "weight_kg": subject.weight_kg, "shoulder_width_m": subject.shoulder_width_m},
        landmarks=landmarks,
        segments=_segments(model, subject, scalings, landmarks),
        ribcage=Ellipsoid(scalings["thorax"].point(model.ribcage.center),
                          model.ribcage.semi_axes.copy()) if subject.ribcage is None
        else Ellipsoid(subject.ribcage.center.copy(), subject.ribcage.semi_axes.copy()),
        glenoid=_glenoid(model.glenoid, landmarks, scalings["humerus"]),
        obstacles={name: _obstacle(obs, scalings[obs.body])
                   for name, obs in model.obstacles.items()},
        muscles={name: _muscle(group, scalings, rm / rm_generic, subject.pcsa_cm2.get(name),
                               model.specific_tension, model.obstacles)
                 for name, group in model.muscles.items()},
        marker_offsets={code: np.array(offset) for code, offset in subject.marker_points.items()}
        or dict(model.marker_offsets),
        provenance={**model.provenance, "scaling": method},
    )
    return Scaling(scaled, subject, method, scalings, rm, rm_generic, before,
                   glenoid_angles(landmarks), (float(theta[0]), float(theta[1])))


def scale_model(model: ShoulderModel, subject: Subject) -> ShoulderModel:
    """A new model scaled to `subject` (SPEC §3); `model` is not changed."""
    return scale(model, subject).model


def _segments(model: ShoulderModel, subject: Subject, scalings: dict[str, BodyScaling],
              landmarks: dict[str, np.ndarray]) -> dict[str, Segment]:
    """Table 2.1 masses (as ratios to the generic subject's), centres of mass mapped, long-bone
    inertias rebuilt (generic tensor plus the change of the Table 2.1 tensor), clavicle and
    scapula inertias by their second moments."""
    generic = model.subject
    new_mass = segment_masses(subject.gender, subject.weight_kg)
    old_mass = segment_masses(generic["gender"], generic["weight_kg"])
    ratios = {body: new_mass[body] / old_mass[body] for body in model.segments}
    masses = {body: seg.mass * ratios[body] for body, seg in model.segments.items()}
    rebuilt = long_bone_inertias(landmarks, masses, subject.gender, subject.height_m)
    generic_rods = long_bone_inertias(model.landmarks,
                                      {body: seg.mass for body, seg in model.segments.items()},
                                      generic["gender"], generic["height_m"])
    out = {}
    for body, seg in model.segments.items():
        if body in LONG_BONE_AXIS:
            inertia = seg.inertia + (rebuilt[body] - generic_rods[body])
        else:
            inertia = _second_moment_inertia(seg.inertia, ratios[body], scalings[body])
        out[body] = replace(seg, mass=masses[body], com=scalings[body].point(seg.com),
                            inertia=inertia, source=f"{seg.source}; scaled (SPEC §3)")
    return out


def _glenoid(glenoid: Glenoid, landmarks: dict[str, np.ndarray],
             humerus: BodyScaling) -> Glenoid:
    """Fossa points from the landmarks; fossa radii with the IG-SG and PG-AG distances; head and
    glenoid sphere radii by the humerus's equal-volume rule (both, so they stay congruent)."""
    height = np.linalg.norm(landmarks["SG"] - landmarks["IG"]) \
        / np.linalg.norm(glenoid.superior - glenoid.inferior)
    width = np.linalg.norm(landmarks["AG"] - landmarks["PG"]) \
        / np.linalg.norm(glenoid.anterior - glenoid.posterior)
    return Glenoid(
        landmarks["GC"], landmarks["IG"], landmarks["SG"], landmarks["PG"], landmarks["AG"],
        landmarks["SN"], humerus.sphere_radius(glenoid.humeral_head_radius),
        humerus.sphere_radius(glenoid.glenoid_radius),
        float(glenoid.radius_inferior_superior * height),
        float(glenoid.radius_posterior_anterior * width))


def _obstacle(obstacle: Obstacle, scaling: BodyScaling) -> Obstacle:
    """Centre mapped; sphere radius by volume, cylinder radius by cross-section, the axis and
    half-length by the map's stretch along it."""
    if obstacle.kind == "cylinder":
        axis, stretch = scaling.direction(obstacle.axis)
        return replace(obstacle, center=scaling.point(obstacle.center), axis=axis,
                       radius=scaling.cylinder_radius(obstacle.radius, obstacle.axis),
                       half_length=obstacle.half_length * stretch)
    return replace(obstacle, center=scaling.point(obstacle.center),
                   radius=scaling.sphere_radius(obstacle.radius))


def _muscle(group: MuscleGroup, scalings: dict[str, BodyScaling], pcsa_ratio: float,
            given_pcsa: float | None, specific_tension: float,
            obstacles: dict[str, Obstacle]) -> MuscleGroup:
    """Attachments, via points and sidesites mapped with their bodies; PCSA by r_m / r_m,g
    (Eq 2.17) unless given; fibre and tendon slack lengths by the rest path-length ratio."""
    def item(p: PathItem) -> PathItem:
        if p.kind == "site":
            return replace(p, point=scalings[p.body].point(p.point))
        if p.sidesite is None:
            return p
        return replace(p, sidesite=scalings[obstacles[p.obstacle].body].point(p.sidesite))

    moved = replace(
        group, origin=Region(group.origin.body, scalings[group.origin.body].point(
            group.origin.points)),
        insertion=Region(group.insertion.body, scalings[group.insertion.body].point(
            group.insertion.points)),
        path=tuple(item(p) for p in group.path))
    length_ratio = moved.rest_path_length() / group.rest_path_length()
    pcsa = group.pcsa_cm2 * pcsa_ratio if given_pcsa is None else given_pcsa
    return replace(moved, pcsa_cm2=pcsa, max_isometric_force=specific_tension * pcsa,
                   optimal_fiber_length=group.optimal_fiber_length * length_ratio,
                   tendon_slack_length=group.tendon_slack_length * length_ratio,
                   max_contraction_velocity=group.max_contraction_velocity * length_ratio)


# ---------------------------------------------------------------------------------------------
# summary


def scaling_summary(scaling: Scaling) -> dict:
    """What the scaling produced, JSON-ready (SI; angles in degrees)."""
    model, subject = scaling.model, scaling.subject
    lengths = long_bone_lengths(subject.gender, subject.height_m)
    segments = {}
    for body, seg in model.segments.items():
        entry = {"mass_kg": seg.mass, "com_m": seg.com.tolist(),
                 "inertia_kg_m2": seg.inertia.tolist()}
        if body in LONG_BONE_AXIS:
            a, b = LONG_BONE_AXIS[body]
            axis = model.landmarks[b] - model.landmarks[a]
            longitudinal = float(axis @ seg.inertia @ axis / (axis @ axis))
            entry.update(table_2_1_length_m=lengths[body],
                         landmark_length_m=float(np.linalg.norm(axis)),
                         longitudinal_inertia_kg_m2=longitudinal,
                         transverse_inertia_kg_m2=float(np.trace(seg.inertia) - longitudinal) / 2)
        segments[body] = entry
    rib = model.ribcage
    return {
        "subject": {"gender": subject.gender, "height_m": subject.height_m,
                    "weight_kg": subject.weight_kg, "shoulder_width_m": subject.shoulder_width_m,
                    "bmi_kg_per_m2": subject.bmi, "source": subject.source,
                    "static_trial": None if subject.static_trial is None
                    else str(subject.static_trial)},
        "method": scaling.method,
        "scale_factors": {body: s.factors.tolist() for body, s in scaling.body_scalings.items()},
        "segments": segments,
        "arm_mass_kg": sum(model.segments[b].mass for b in LONG_BONE_AXIS),
        "muscle_percentage": {"subject": scaling.muscle_percentage,
                              "generic": scaling.generic_muscle_percentage,
                              "pcsa_ratio": scaling.muscle_percentage
                              / scaling.generic_muscle_percentage},
        "ribcage": {"center_m": rib.center.tolist(), "semi_axes_m": rib.semi_axes.tolist(),
                    "dilation_ts_m": dilation_through(rib, model.landmarks["TS"]),
                    "dilation_ai_m": dilation_through(rib, model.landmarks["AI"])},
        "glenoid": {
            "generic_inclination_deg": math.degrees(scaling.generic_glenoid.inclination),
            "generic_version_deg": math.degrees(scaling.generic_glenoid.version),
            "inclination_deg": math.degrees(scaling.glenoid.inclination),
            "version_deg": math.degrees(scaling.glenoid.version),
            "rotation_about_y_s_deg": math.degrees(scaling.glenoid_rotation[0]),
            "rotation_about_z_s_deg": math.degrees(scaling.glenoid_rotation[1]),
            "pivot": "GH"},
        "muscles": {name: {"pcsa_cm2": g.pcsa_cm2, "max_isometric_force_n": g.max_isometric_force,
                           "pcsa_source": "subject file" if name in subject.pcsa_cm2
                           else "generic x r_m ratio (Eq 2.17)",
                           "optimal_fiber_length_m": g.optimal_fiber_length,
                           "tendon_slack_length_m": g.tendon_slack_length}
                    for name, g in model.muscles.items()},
    }


def write_summary(scaling: Scaling, path: str | Path) -> Path:
    """Write `scaling_summary` as indented JSON."""
    path = Path(path)
    path.write_text(json.dumps(scaling_summary(scaling), indent=2) + "\n", encoding="utf-8")
    return path
