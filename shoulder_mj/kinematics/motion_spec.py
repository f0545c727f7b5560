"""Motion specification files (TOML, docs/kinematics.md): a preset with optional start and end
elevations, or the end conditions of the independent coordinates (SPEC §4, GUI option 1)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.kinematics.motion import Motion, generate_motion
from shoulder_mj.kinematics.rhythm import PRESETS, preset_motion
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.io.textfiles import read_toml

_SPEC_TABLES = {  # TOML table [deg, deg/s, deg/s²] -> generate_motion keyword [rad, ...]
    "initial_deg": "initial",
    "final_deg": "final",
    "initial_velocity_deg_s": "initial_velocity",
    "final_velocity_deg_s": "final_velocity",
    "initial_acceleration_deg_s2": "initial_acceleration",
    "final_acceleration_deg_s2": "final_acceleration",
}
_SPEC_NUMBERS = ("duration_s", "samples", "start_elevation_deg", "end_elevation_deg")


def motion_from_spec(path: str | Path, skeleton: Skeleton, duration: float | None = None,
                     samples: int | None = None) -> Motion:
    """The motion a TOML specification describes (docs/kinematics.md): either ``preset`` with
    optional start/end elevations, or tables of independent coordinates [deg, deg/s, deg/s²].
    ``duration`` [s] and ``samples``, when given, override the file's."""
    path = Path(path)
    spec = read_toml(path, "motion specification")
    known = ("preset", *_SPEC_NUMBERS, *_SPEC_TABLES)
    for key, value in spec.items():
        if key not in known:
            raise InputFileError(f"{path}: unknown key {key!r}; known: {', '.join(known)}")
        if key in _SPEC_NUMBERS and (isinstance(value, bool)
                                     or not isinstance(value, (int, float))):
            raise InputFileError(f"{path}: {key} must be a number, got {value!r}")
    duration = duration if duration is not None else float(spec.get("duration_s", 3.0))
    samples = samples if samples is not None else spec.get("samples", 151)
    try:
        if "preset" in spec:
            tables = [t for t in _SPEC_TABLES if t in spec]
            if tables or spec["preset"] not in PRESETS:
                raise InputFileError(
                    f"{path}: preset {spec['preset']!r} " + (
                        f"cannot be combined with [{'], ['.join(tables)}]" if tables else
                        f"is unknown; known: {', '.join(PRESETS)}"))
            return preset_motion(spec["preset"], duration, samples, skeleton=skeleton,
                                 start_elevation=np.radians(spec.get("start_elevation_deg", 0.0)),
                                 end_elevation=np.radians(spec.get("end_elevation_deg", 150.0)))
        conditions = {}
        for table, keyword in _SPEC_TABLES.items():
            values = spec.get(table, {})
            if not isinstance(values, dict):
                raise InputFileError(f"{path}: [{table}] must be a table of coordinate = value")
            for name, value in values.items():
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise InputFileError(f"{path}: [{table}] {name} must be a number, "
                                         f"got {value!r}")
            conditions[keyword] = {name: np.radians(value) for name, value in values.items()}
        return generate_motion(skeleton, conditions.pop("initial"), conditions.pop("final"),
                               duration, samples, **conditions)
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"{path}: {exc}") from None
