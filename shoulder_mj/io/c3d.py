"""Opening C3D files (ezc3d) with errors that name the file and the missing parameter."""

from __future__ import annotations

from pathlib import Path

import ezc3d

from shoulder_mj.errors import InputFileError


def open_c3d(path: Path, group: str, required: tuple[str, ...]) -> tuple[ezc3d.c3d, dict]:
    """The C3D file and its parameter `group` (e.g. POINT, ANALOG), checking that every key in
    `required` is present and not empty."""
    if not path.is_file():
        raise InputFileError(f"{path}: no such C3D file")
    try:
        c3d = ezc3d.c3d(str(path))
    except (RuntimeError, OSError) as exc:
        raise InputFileError(f"{path}: cannot read C3D file: {exc}") from exc
    parameters = c3d["parameters"].get(group)
    if parameters is None:
        raise InputFileError(f"{path}: no {group} parameters")
    for key in required:
        if key not in parameters or len(parameters[key]["value"]) == 0:
            raise InputFileError(f"{path}: parameter {group}:{key} is missing or empty")
    return c3d, parameters
