"""OpenSim storage files (.mot / .sto), the format motions and results are written in (DESIGN.md).

Layout: header lines (an optional name line, then ``key=value`` lines such as ``version=1``,
``nRows=``, ``nColumns=``, ``inDegrees=yes|no`` and any others OpenSim writes, e.g.
``DataType=double``, ``OpenSimVersion=4.5``; free-text lines are allowed), ``endheader``, one
tab-separated line of column labels (``time`` first), then one line of numbers per row.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.io.textfiles import read_lines

_COUNT_KEYS = ("nRows", "nColumns")
_RESERVED_KEYS = ("version", *_COUNT_KEYS, "inDegrees")


@dataclass(frozen=True, eq=False)
class Storage:
    """A table of time series as stored in a .mot / .sto file.

    columns: column labels, ``time`` [s] first by convention; data: (n_rows, n_columns) values;
    in_degrees: whether the rotational columns are in [deg] (``inDegrees=yes``) or [rad];
    name: the first header line (the file stem when a file has none, as OpenSim 4 writes them);
    metadata: the ``key=value`` header lines other than version, nRows, nColumns, inDegrees.
    """

    columns: tuple[str, ...]
    data: np.ndarray
    in_degrees: bool
    name: str
    metadata: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        columns = tuple(self.columns)
        for label in columns:
            if not isinstance(label, str) or not label or label != label.strip() or "\t" in label:
                raise InvalidParameterError(f"bad column label {label!r}: need a non-empty "
                                            "string without tabs or surrounding blanks")
        duplicates = sorted({c for c in columns if columns.count(c) > 1})
        if duplicates:
            raise InvalidParameterError(f"duplicate column labels: {', '.join(duplicates)}")
        data = np.array(self.data, dtype=float)  # a copy: the caller's array is not kept
        if data.ndim != 2 or data.shape[1] != len(columns):
            raise InvalidParameterError(f"data of shape {data.shape} does not match "
                                        f"{len(columns)} columns (need n_rows x {len(columns)})")
        data.setflags(write=False)
        if not self.name or "\n" in self.name or "=" in self.name:
            raise InvalidParameterError(f"bad storage name {self.name!r}: need a non-empty "
                                        "single line without '='")
        metadata = {str(k): str(v) for k, v in self.metadata.items()}
        for key, value in metadata.items():
            if key in _RESERVED_KEYS:
                raise InvalidParameterError(f"metadata key {key!r} is written by write_storage "
                                            f"itself; reserved keys: {', '.join(_RESERVED_KEYS)}")
            if not key or "=" in key or "\n" in key + value or key != key.strip():
                raise InvalidParameterError(f"bad metadata entry {key!r}={value!r}")
        object.__setattr__(self, "columns", columns)
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "metadata", metadata)

    def column(self, name: str) -> np.ndarray:
        """Values of column ``name`` (read-only view)."""
        if name not in self.columns:
            raise InvalidParameterError(f"unknown column {name!r}; "
                                        f"known: {', '.join(self.columns)}")
        return self.data[:, self.columns.index(name)]

    @property
    def time(self) -> np.ndarray:
        """The ``time`` column [s]."""
        return self.column("time")


def in_radians(storage: Storage, angle_columns: Iterable[str]) -> Storage:
    """The same storage with ``angle_columns`` in [rad] and ``in_degrees`` False.

    OpenSim's ``inDegrees`` applies to rotational columns only, and the file does not say which
    those are: the caller names them. A storage already in radians is returned unchanged.
    """
    angle_columns = tuple(angle_columns)
    for name in angle_columns:
        storage.column(name)  # validates the name
    if not storage.in_degrees:
        return storage
    data = storage.data.copy()
    for name in angle_columns:
        j = storage.columns.index(name)
        data[:, j] = np.deg2rad(data[:, j])
    return Storage(storage.columns, data, False, storage.name, storage.metadata)


def read_storage(path: str | Path) -> Storage:
    """Read a .mot / .sto file (ours or OpenSim's); errors name the file and line."""
    path = Path(path)
    lines = read_lines(path, "storage file")
    try:
        end = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    except StopIteration:
        raise InputFileError(f"{path}: no 'endheader' line; not an OpenSim storage file") from None

    name = path.stem
    metadata: dict[str, str] = {}
    counts: dict[str, tuple[int, int]] = {}  # key -> (value, line number)
    in_degrees = False  # OpenSim's default when the header does not say
    for number, line in enumerate(lines[:end], start=1):
        if "=" not in line:
            if number == 1 and line.strip():
                name = line.strip()
            continue  # free-text header lines (OpenSim writes some)
        key, value = (part.strip() for part in line.split("=", 1))
        if key in _COUNT_KEYS:
            try:
                counts[key] = (int(value), number)
            except ValueError:
                raise InputFileError(f"{path}, line {number}: {key} must be an integer, "
                                     f"got {value!r}") from None
        elif key == "inDegrees":
            if value.lower() not in ("yes", "no"):
                raise InputFileError(f"{path}, line {number}: inDegrees must be yes or no, "
                                     f"got {value!r}")
            in_degrees = value.lower() == "yes"
        elif key != "version":
            metadata[key] = value

    label_number = end + 2
    if len(lines) <= end + 1 or not lines[end + 1].strip():
        raise InputFileError(f"{path}, line {label_number}: expected the column labels "
                             "after 'endheader'")
    label_line = lines[end + 1]
    columns = tuple(s.strip() for s in (label_line.split("\t") if "\t" in label_line
                                         else label_line.split()))
    rows = []
    for number, line in enumerate(lines[end + 2:], start=label_number + 1):
        if not line.strip():
            continue
        fields = line.split()
        if len(fields) != len(columns):
            raise InputFileError(f"{path}, line {number}: {len(fields)} values, expected "
                                 f"{len(columns)} (one per column label)")
        try:
            rows.append([float(v) for v in fields])
        except ValueError:
            column = next(j for j, v in enumerate(fields) if not _is_float(v))
            raise InputFileError(f"{path}, line {number}, column {column + 1} "
                                 f"({columns[column]}): not a number: {fields[column]!r}") from None
    data = np.array(rows, dtype=float).reshape(len(rows), len(columns))

    found = {"nRows": data.shape[0], "nColumns": len(columns)}
    for key, (value, number) in counts.items():
        if value != found[key]:
            raise InputFileError(f"{path}, line {number}: header says {key}={value} but the "
                                 f"file has {found[key]}")
    try:
        return Storage(columns, data, in_degrees, name, metadata)
    except InvalidParameterError as exc:
        raise InputFileError(f"{path}: {exc}") from None


def write_storage(path: str | Path, storage: Storage) -> None:
    """Write ``storage`` as an OpenSim storage file (version 1 header, tab-separated).

    Numbers are written with Python's shortest round-trip representation: reading the file
    back gives the same values bit for bit.
    """
    header = [
        storage.name,
        "version=1",
        f"nRows={storage.data.shape[0]}",
        f"nColumns={len(storage.columns)}",
        f"inDegrees={'yes' if storage.in_degrees else 'no'}",
        *(f"{key}={value}" for key, value in storage.metadata.items()),
        "endheader",
        "\t".join(storage.columns),
    ]
    body = ("\t".join(map(repr, row)) for row in storage.data.tolist())
    Path(path).write_text("\n".join([*header, *body]) + "\n")


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
