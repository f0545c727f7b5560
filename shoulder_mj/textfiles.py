"""Reading the project's small text inputs (TOML settings, line-based data files) with errors
that name the file and what it was meant to be."""

from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import InputFileError


def read_toml(path: str | Path, what: str) -> dict:
    """The tables of a TOML file; `what` names it in errors ("subject file", "weights", ...)."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"{path}: cannot read {what}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputFileError(f"{path}: {what} is not valid TOML: {exc}") from None


def read_lines(path: str | Path, what: str) -> list[str]:
    """The lines of a text file; `what` names it in errors ("TRC file", ...)."""
    path = Path(path)
    try:
        return path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"{path}: cannot read {what}: {exc}") from exc
