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
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.model.definition import ShoulderModel, load_model
from shoulder_mj.names import MUSCLE_GROUPS
from shoulder_mj.io.textfiles import read_toml

GENDERS: tuple[str, ...] = ("male", "female")
HEIGHT_RANGE_M = (0.0, 2.5)  # exclusive low, inclusive high
WEIGHT_RANGE_KG = (20.0, 300.0)
SHOULDER_WIDTH_RANGE_M = (0.2, 0.6)
GLENOID_ANGLE_LIMIT_DEG = 90.0  # |alpha| below it: the fossa still faces laterally
SUBJECT_KEYS: tuple[str, ...] = (
    "gender", "height_m", "weight_kg", "shoulder_width_m", "glenoid_inclination_deg",
    "glenoid_version_deg", "pcsa_cm2", "static_trial",
)  # fmt: skip


@dataclass(frozen=True)
class Subject:
    """Anthropometry of one subject (SI; angles [rad]). `glenoid_inclination` and
    `glenoid_version` None keep the generic model's angles; `pcsa_cm2` [cm²] per muscle group
    replaces the r_m scaling of that group; `static_trial` is a marker file (TRC or C3D)."""

    gender: str
    height_m: float
    weight_kg: float
    shoulder_width_m: float
    glenoid_inclination: float | None = None
    glenoid_version: float | None = None
    pcsa_cm2: Mapping[str, float] = field(default_factory=dict)
    static_trial: Path | None = None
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
                       source=str(path))
    except InvalidParameterError as exc:
        raise InputFileError(f"{path}: {exc}") from None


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
