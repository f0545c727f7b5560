"""A subject to scale the generic model to (SPEC §3, thesis section 2.2.4), and its TOML file.

A subject file is flat TOML; every key is optional (omitted keys take the generic model's values):

    gender = "female"              # "male" or "female" (Table 2.1, Eq 2.17)
    height_m = 1.65                # l_H
    weight_kg = 60.0               # m_B
    shoulder_width_m = 0.31        # l_W, distance between the left and right AA
    glenoid_inclination_deg = 50.0 # alpha_GI (Eq 2.15; sign convention in docs/scaling.md)
    glenoid_version_deg = -5.0     # alpha_GV
    static_trial = "static.trc"    # optional marker trial, relative to this file
    [pcsa_cm2]                     # optional PCSAs that override the r_m scaling (Eq 2.17)
    supraspinatus = 10.42
    [segment_factors]              # optional per-body factors along the thorax axes, instead of
    thorax = [1.02, 1.02, 1.02]    # Eq 2.13 (bodies left out take their parent's)
    clavicle = [1.15, 1.15, 1.15]
    [ribcage]                      # optional ribcage ellipsoid of the scaled model [m], thorax
    center = [0.0, -0.03, -0.17]   # frame (TS and AI keep their dilations through the rest
    semi_axes = [0.14, 0.09, 0.15] # posture, SPEC §3)
    [gh_estimate]                  # optional: the subject's GH-EM and GH-EL distances [m] for
    gh_em_m = 0.2496               # GH estimated from a tracked scapula (SPEC §4), measured on
    gh_el_m = 0.2404               # `trial`; all three keys needed
    trial = "ABD02.trc"
    [marker_points]                # optional: where the subject's marker sits against the
    AA = [0.009, -0.003, 0.005]    # model's landmark, in the landmark's body frame at rest [m]
                                   # (norm <= MARKER_OFFSET_LIMIT_M); the IK matches the marker
                                   # to landmark + offset, the bones keep their landmarks

`shoulder-mj ik --scale auto` writes such a file (``write_subject``) for the subject it fits to a
trial: every command then rebuilds that model with ``--subject``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.model.definition import PARENT, Ellipsoid, ShoulderModel, load_model
from shoulder_mj.names import LANDMARKS, MUSCLE_GROUPS, THORAX_LANDMARKS
from shoulder_mj.io.textfiles import read_toml

GENDERS: tuple[str, ...] = ("male", "female")
HEIGHT_RANGE_M = (0.0, 2.5)  # exclusive low, inclusive high
WEIGHT_RANGE_KG = (20.0, 300.0)
SHOULDER_WIDTH_RANGE_M = (0.2, 0.6)
SEGMENT_FACTOR_RANGE = (0.3, 3.0)
"""Plausible scale factor of one body against the generic model's (exclusive)."""
BODIES: tuple[str, ...] = ("thorax", *PARENT)
HUMERUS_DISTANCE_RANGE_M = (0.0, 1.0)
"""GH-EM and GH-EL distances [m] of ``HumerusDistances`` (exclusive)."""
MARKER_OFFSET_LIMIT_M = 0.03
"""Largest distance [m] of a marker's point from its landmark (``[marker_points]``): a skin
marker sits over the bone, a lab's GH near the head centre (the Seth et al. 2019 subject: AA
9.8-19.2 mm, GH 1.8-12.6 mm; docs/real_subject.md)."""
GLENOID_ANGLE_LIMIT_DEG = 90.0  # |alpha| below it: the fossa still faces laterally
SUBJECT_KEYS: tuple[str, ...] = (
    "gender", "height_m", "weight_kg", "shoulder_width_m", "glenoid_inclination_deg",
    "glenoid_version_deg", "pcsa_cm2", "static_trial", "segment_factors", "ribcage",
    "gh_estimate", "marker_points",
)  # fmt: skip


@dataclass(frozen=True)
class HumerusDistances:
    """GH's distances [m] from EM and EL, the humerus circle of the tracked-scapula GH estimate
    (``kinematics.gh_estimation.estimate_gh_tracked_scapula``), and the marker trial they were
    measured on."""

    gh_em_m: float
    gh_el_m: float
    trial: str

    def __post_init__(self) -> None:
        for name in ("gh_em_m", "gh_el_m"):
            _check_range(f"gh_estimate.{name}", getattr(self, name), *HUMERUS_DISTANCE_RANGE_M,
                         "m", low_inclusive=False, high_inclusive=False)
            object.__setattr__(self, name, float(getattr(self, name)))
        if not isinstance(self.trial, str) or not self.trial:
            raise InvalidParameterError(f"subject field 'gh_estimate.trial' must name the "
                                        f"marker trial, got {self.trial!r}")

    @property
    def distances(self) -> tuple[float, float]:
        """(GH-EM, GH-EL) [m]."""
        return self.gh_em_m, self.gh_el_m


@dataclass(frozen=True)
class Subject:
    """Anthropometry of one subject (SI; angles [rad]). `glenoid_inclination` and
    `glenoid_version` None keep the generic model's angles; `pcsa_cm2` [cm²] per muscle group
    replaces the r_m scaling of that group; `static_trial` is a marker file (TRC or C3D);
    `segment_factors` body -> 3 factors along the thorax axes (given: they replace Eq 2.13;
    bodies left out take their parent's); `ribcage` the scaled model's ribcage ellipsoid
    (None: the generic one carried by the thorax scaling); `gh_estimate` the humerus
    distances a tracked-scapula GH estimate takes instead of the trial's own (None: the
    trial's); `marker_points` landmark code -> offset [m] of the subject's skin marker from
    the model's landmark in its body frame at rest (the IK's marker points; left out: the
    landmark itself)."""

    gender: str
    height_m: float
    weight_kg: float
    shoulder_width_m: float
    glenoid_inclination: float | None = None
    glenoid_version: float | None = None
    pcsa_cm2: Mapping[str, float] = field(default_factory=dict)
    static_trial: Path | None = None
    segment_factors: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)
    ribcage: Ellipsoid | None = None
    gh_estimate: HumerusDistances | None = None
    marker_points: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)
    source: str = ""

    def __post_init__(self) -> None:
        if self.gender not in GENDERS:
            raise InvalidParameterError(f"subject field 'gender': unknown gender "
                                        f"{self.gender!r}; known: {', '.join(GENDERS)}")
        _check_range("height_m", self.height_m, *HEIGHT_RANGE_M, "m", low_inclusive=False)
        _check_range("weight_kg", self.weight_kg, *WEIGHT_RANGE_KG, "kg")
        _check_range("shoulder_width_m", self.shoulder_width_m, *SHOULDER_WIDTH_RANGE_M, "m")
        limit = math.radians(GLENOID_ANGLE_LIMIT_DEG)
        for name in ("glenoid_inclination", "glenoid_version"):
            value = getattr(self, name)
            if value is not None:
                _check_range(name, value, -limit, limit, "rad", low_inclusive=False,
                             high_inclusive=False)
        if not isinstance(self.pcsa_cm2, Mapping):
            raise InvalidParameterError(f"subject field 'pcsa_cm2' must map muscle groups to "
                                        f"cm², got {self.pcsa_cm2!r}")
        pcsa = {}
        for group, value in self.pcsa_cm2.items():
            if group not in MUSCLE_GROUPS:
                raise InvalidParameterError(f"subject field 'pcsa_cm2': unknown muscle group "
                                            f"{group!r}; known: {', '.join(MUSCLE_GROUPS)}")
            if not _is_number(value) or value <= 0:
                raise InvalidParameterError(f"subject field 'pcsa_cm2.{group}': must be a "
                                            f"positive number of cm², got {value!r}")
            pcsa[group] = float(value)
        object.__setattr__(self, "pcsa_cm2", MappingProxyType(pcsa))
        if self.static_trial is not None:
            object.__setattr__(self, "static_trial", Path(self.static_trial))
        object.__setattr__(self, "segment_factors", _segment_factors(self.segment_factors))
        if self.segment_factors and self.static_trial is not None:
            raise InvalidParameterError("subject fields 'segment_factors' and 'static_trial' "
                                        "both scale the bones: give one")
        if self.ribcage is not None:
            _check_ribcage(self.ribcage)
        object.__setattr__(self, "marker_points", _marker_points(self.marker_points))
        for name in ("height_m", "weight_kg", "shoulder_width_m", "glenoid_inclination",
                     "glenoid_version"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def bmi(self) -> float:
        """Body mass index m_B / l_H² [kg/m²] (Eq 2.17)."""
        return self.weight_kg / self.height_m**2


def generic_subject(model: ShoulderModel) -> Subject:
    """The subject the model was built for (its `subject` table), keeping its glenoid angles."""
    s = model.subject
    return Subject(s["gender"], s["height_m"], s["weight_kg"], s["shoulder_width_m"],
                   source=f"{model.source} [subject]")


def read_subject(path: str | Path, model: ShoulderModel | None = None) -> Subject:
    """Read and validate a subject TOML file; omitted keys take `model`'s subject values (the
    built-in generic model when None). Errors name the file and the field."""
    return subject_from_table(read_toml(path, "subject file"), path, model)


def subject_from_table(table: dict, path: str | Path, model: ShoulderModel | None = None
                       ) -> Subject:
    """A subject from the keys of a subject file (`path` names it in errors and anchors a
    relative static_trial); omitted keys take `model`'s subject values."""
    path = Path(path)
    unknown = [key for key in table if key not in SUBJECT_KEYS]
    if unknown:
        raise InputFileError(f"{path}: unknown key{'s' if len(unknown) > 1 else ''} "
                             f"{', '.join(map(repr, unknown))}; known: {', '.join(SUBJECT_KEYS)}")
    generic = (model or load_model()).subject
    values = {key: table.get(key, generic[key])
              for key in ("gender", "height_m", "weight_kg", "shoulder_width_m")}
    try:
        angles = {}
        for key in ("glenoid_inclination_deg", "glenoid_version_deg"):
            if key in table:
                _check_range(key, table[key], -GLENOID_ANGLE_LIMIT_DEG, GLENOID_ANGLE_LIMIT_DEG,
                             "deg", low_inclusive=False, high_inclusive=False)
                angles[key.removesuffix("_deg")] = math.radians(table[key])
        return Subject(**values, **angles, pcsa_cm2=table.get("pcsa_cm2", {}),
                       static_trial=_static_trial(path, table.get("static_trial")),
                       segment_factors=table.get("segment_factors", {}),
                       ribcage=_ribcage(table.get("ribcage")),
                       gh_estimate=_gh_estimate(table.get("gh_estimate")),
                       marker_points=table.get("marker_points", {}), source=str(path))
    except InvalidParameterError as exc:
        raise InputFileError(f"{path}: {exc}") from None


def write_subject(path: str | Path, subject: Subject, comment: str = "") -> Path:
    """Write `subject` as a subject file ``read_subject`` reads back to the same values
    (numbers as Python's shortest round-trip form); `comment` lines go first, after '#'."""
    path = Path(path)
    lines = [f"# {line}" for line in comment.splitlines()]
    lines += [f'gender = "{subject.gender}"', f"height_m = {subject.height_m!r}",
              f"weight_kg = {subject.weight_kg!r}",
              f"shoulder_width_m = {subject.shoulder_width_m!r}"]
    for name in ("glenoid_inclination", "glenoid_version"):
        if getattr(subject, name) is not None:
            lines.append(f"{name}_deg = {math.degrees(getattr(subject, name))!r}")
    if subject.static_trial is not None:
        lines.append(f'static_trial = "{subject.static_trial.as_posix()}"')
    if subject.pcsa_cm2:
        lines += ["", "[pcsa_cm2]", *(f"{g} = {v!r}" for g, v in subject.pcsa_cm2.items())]
    if subject.segment_factors:
        lines += ["", "[segment_factors]", *(
            f"{body} = [{', '.join(repr(f) for f in factors)}]"
            for body, factors in subject.segment_factors.items())]
    if subject.ribcage is not None:
        lines += ["", "[ribcage]",
                  *(f"{key} = [{', '.join(repr(float(v)) for v in getattr(subject.ribcage, key))}]"
                    for key in ("center", "semi_axes"))]
    if subject.gh_estimate is not None:
        g = subject.gh_estimate
        lines += ["", "[gh_estimate]", f"gh_em_m = {g.gh_em_m!r}", f"gh_el_m = {g.gh_el_m!r}",
                  f"trial = {_toml_string(g.trial)}"]
    if subject.marker_points:
        lines += ["", "[marker_points]", *(
            f"{code} = [{', '.join(repr(v) for v in offset)}]"
            for code, offset in subject.marker_points.items())]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _segment_factors(table) -> Mapping[str, tuple[float, float, float]]:
    """`segment_factors` checked: known bodies, three factors each inside SEGMENT_FACTOR_RANGE;
    bodies left out take their parent's (the thorax is needed when any is given)."""
    if not isinstance(table, Mapping):
        raise InvalidParameterError(f"subject field 'segment_factors' must map bodies to three "
                                    f"factors, got {table!r}")
    if not table:
        return MappingProxyType({})
    unknown = [body for body in table if body not in BODIES]
    if unknown:
        raise InvalidParameterError(f"subject field 'segment_factors': unknown body "
                                    f"{unknown[0]!r}; known: {', '.join(BODIES)}")
    if "thorax" not in table:
        raise InvalidParameterError("subject field 'segment_factors' needs the thorax's")
    out: dict[str, tuple[float, float, float]] = {}
    for body in BODIES:
        if body not in table:
            out[body] = out[PARENT[body]]
            continue
        factors = table[body]
        where = f"segment_factors.{body}"
        if isinstance(factors, (str, bytes)) or not hasattr(factors, "__len__") \
                or len(factors) != 3:
            raise InvalidParameterError(f"subject field '{where}' must be three factors (thorax "
                                        f"x, y, z), got {factors!r}")
        for value in factors:
            _check_range(where, value, *SEGMENT_FACTOR_RANGE, "", low_inclusive=False,
                         high_inclusive=False)
        out[body] = tuple(float(v) for v in factors)
    return MappingProxyType(out)


def _ribcage(table) -> Ellipsoid | None:
    """The `[ribcage]` table of a subject file as an Ellipsoid (None when absent)."""
    if table is None:
        return None
    if not isinstance(table, Mapping) or set(table) != {"center", "semi_axes"}:
        raise InvalidParameterError(f"subject field 'ribcage' must have center and semi_axes "
                                    f"(three numbers each, m), got {table!r}")
    values = {}
    for key in ("center", "semi_axes"):
        vector = table[key]
        if not isinstance(vector, list) or len(vector) != 3 \
                or not all(_is_number(v) for v in vector):
            raise InvalidParameterError(f"subject field 'ribcage.{key}' must be three numbers "
                                        f"[m], got {vector!r}")
        values[key] = [float(v) for v in vector]
    return Ellipsoid(np.array(values["center"]), np.array(values["semi_axes"]))


def _gh_estimate(table) -> HumerusDistances | None:
    """The `[gh_estimate]` table of a subject file (None when absent): all three keys."""
    if table is None:
        return None
    keys = ("gh_em_m", "gh_el_m", "trial")
    if not isinstance(table, Mapping):
        raise InvalidParameterError(f"subject field 'gh_estimate' must be a table of "
                                    f"{', '.join(keys)}, got {table!r}")
    for key in (*keys, *table):
        if key not in keys:
            raise InvalidParameterError(f"subject field 'gh_estimate.{key}': unknown key; "
                                        f"known: {', '.join(keys)}")
        if key not in table:
            raise InvalidParameterError(f"subject field 'gh_estimate.{key}' is missing "
                                        f"(needed: {', '.join(keys)})")
    return HumerusDistances(table["gh_em_m"], table["gh_el_m"], table["trial"])


def _marker_points(table) -> Mapping[str, tuple[float, float, float]]:
    """`marker_points` checked: landmarks of a moving body, three numbers [m] each, no
    farther than MARKER_OFFSET_LIMIT_M from the landmark."""
    if not isinstance(table, Mapping):
        raise InvalidParameterError(f"subject field 'marker_points' must map landmarks to "
                                    f"three offsets [m], got {table!r}")
    moving = [code for code in LANDMARKS if code not in THORAX_LANDMARKS]
    out: dict[str, tuple[float, float, float]] = {}
    for code, offset in table.items():
        where = f"marker_points.{code}"
        if code not in moving:
            raise InvalidParameterError(f"subject field '{where}': not a landmark of a moving "
                                        f"body; known: {', '.join(moving)}")
        if isinstance(offset, (str, bytes)) or not hasattr(offset, "__len__") \
                or len(offset) != 3 or not all(_is_number(v) for v in offset):
            raise InvalidParameterError(f"subject field '{where}' must be three numbers [m] "
                                        f"(body frame x, y, z), got {offset!r}")
        distance = math.hypot(*offset)
        if distance > MARKER_OFFSET_LIMIT_M:
            raise InvalidParameterError(f"subject field '{where}' is {distance:.4g} m from the "
                                        f"landmark, beyond {MARKER_OFFSET_LIMIT_M:g} m")
        out[code] = tuple(float(v) for v in offset)
    return MappingProxyType(out)


def _toml_string(text: str) -> str:
    """``text`` as a TOML basic string."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _check_ribcage(ribcage: Ellipsoid) -> None:
    for name, value in zip("xyz", ribcage.semi_axes):
        _check_range(f"ribcage.semi_axes {name}", value, 0.0, 1.0, "m", low_inclusive=False)


def _static_trial(path: Path, trial) -> Path | None:
    """The marker file named by `static_trial`, relative to the subject file."""
    if trial is None:
        return None
    if not isinstance(trial, str) or not trial:
        raise InvalidParameterError(f"subject field 'static_trial' must be a file path, "
                                    f"got {trial!r}")
    resolved = (path.parent / trial).resolve()
    if not resolved.is_file():
        raise InvalidParameterError(f"subject field 'static_trial': no such file {resolved}")
    return resolved


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _check_range(name: str, value, low: float, high: float, unit: str,
                 low_inclusive: bool = True, high_inclusive: bool = True) -> None:
    if not _is_number(value):
        raise InvalidParameterError(f"subject field '{name}' must be a number, got {value!r}")
    above = value >= low if low_inclusive else value > low
    below = value <= high if high_inclusive else value < high
    if not (above and below):
        interval = ("[" if low_inclusive else "(") + f"{low:g}, {high:g}" \
            + ("]" if high_inclusive else ")")
        raise InvalidParameterError(f"subject field '{name}' = {value!r} {unit} is outside "
                                    f"{interval} {unit}")
