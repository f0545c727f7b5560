"""Reading the project's small text inputs (TOML settings, line-based data files) with errors
that name the file and what it was meant to be."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Sequence
from pathlib import Path

from shoulder_mj.errors import InputFileError


def read_toml(path: str | Path, what: str) -> dict:
    """The tables of a TOML file; `what` names it in errors ("subject file", "weights", ...)."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"{path}: cannot read {what}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputFileError(f"{path}: {what} is not valid TOML: {exc}") from None


def toml_number(value, where: str, integer: bool = False) -> float | int:
    """A TOML value that must be a finite number (an integer when `integer`); `where` names
    the file and key in the error ("posture.toml: gh_elevation")."""
    kind = "an integer" if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)):
        raise InputFileError(f"{where} must be {kind}, got {value!r}")
    if not math.isfinite(value):
        raise InputFileError(f"{where} must be finite, got {value!r}")
    return value


def read_lines(path: str | Path, what: str) -> list[str]:
    """The lines of a text file; `what` names it in errors ("TRC file", ...)."""
    path = Path(path)
    try:
        return path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"{path}: cannot read {what}: {exc}") from exc


def read_name_mapping(
    path: str | Path, table: str, known: Sequence[str], kind: str
) -> dict[str, str]:
    """Read the ``[table]`` of a TOML file mapping outside labels to names in ``known``.

    Every value must be one of ``known`` (a ``kind``, e.g. "landmark code") and no two labels may
    map to the same name; errors name the file (and the line, for TOML syntax errors).
    """
    path = Path(path)
    document = read_toml(path, "mapping file")
    mapping = document.get(table)
    if not isinstance(mapping, dict):
        raise InputFileError(f"{path}: no [{table}] table (found: "
                             f"{', '.join(document) or 'nothing'})")
    for label, name in mapping.items():
        if not isinstance(name, str):
            raise InputFileError(f"{path}: [{table}] {label!r} must map to a {kind} string, "
                                 f"got {name!r}")
        if name not in known:
            raise InputFileError(f"{path}: [{table}] {label!r} maps to unknown {kind} {name!r}; "
                                 f"known: {', '.join(known)}")
    names = list(mapping.values())
    for name in sorted({n for n in names if names.count(n) > 1}):
        labels = ", ".join(repr(k) for k, v in mapping.items() if v == name)
        raise InputFileError(f"{path}: [{table}] maps several labels ({labels}) to {kind} "
                             f"{name!r}")
    return dict(mapping)
