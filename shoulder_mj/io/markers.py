"""Marker trajectories: TRC and C3D readers, TRC writer, gaps, renaming, filtering (SPEC §4).

Positions are in [m] inside (DESIGN.md units); files in mm, cm or m are converted on reading.
A missing marker in a frame is NaN (TRC: empty fields or NaN; C3D: NaN or a negative residual).
Marker names are the landmark codes of DESIGN.md; a small TOML mapping file renames another
lab's labels (``[markers]`` table, ``LabLabel = "AC"``) or defines a lab marker as a weighted
combination of landmarks (``centijc7 = { IJ = 0.5, C7 = 0.5 }``, weights summing to 1): the
model then places that combination of its landmarks on the lab marker (docs/kinematics.md).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.io.c3d import open_c3d
from shoulder_mj.io.sampled import checked_samples
from shoulder_mj.io.filtering import lowpass
from shoulder_mj.names import LANDMARKS
from shoulder_mj.io.textfiles import read_lines, read_toml

UNIT_SCALES: dict[str, float] = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}
"""Length units accepted in marker files, as factors to [m]."""

_AXES = ("x", "y", "z")
BODY_SPAN_M = (0.05, 2.5)
"""Plausible largest distance between markers on one person [m]: a span outside it means the
file's length unit is wrong (a TRC in mm labelled m spans hundreds of 'metres')."""
RATE_TOLERANCE = 0.01
"""Largest relative disagreement of a TRC's DataRate with its Time column."""


@dataclass(frozen=True)
class Gap:
    """A run of frames where a marker is missing: frame indices (0-based) first..last inclusive."""

    first_frame: int
    last_frame: int

    @property
    def n_frames(self) -> int:
        """Number of missing frames."""
        return self.last_frame - self.first_frame + 1


@dataclass(frozen=True, eq=False)
class MarkerTrajectories:
    """Marker positions over time.

    names: marker names; time: (n_frames,) [s], increasing; positions: (n_frames, n_markers, 3)
    [m], NaN where a marker is missing; rate: frame rate [Hz]; units: the length unit of the
    file they were read from (positions are in [m] whatever it is), for writing results back.
    """

    names: tuple[str, ...]
    time: np.ndarray
    positions: np.ndarray
    rate: float
    units: str = "m"

    def __post_init__(self) -> None:
        names = tuple(self.names)
        for name in names:
            if not isinstance(name, str) or not name.strip() or "\t" in name:
                raise InvalidParameterError(f"bad marker name {name!r}: need a non-empty string "
                                            "without tabs")
        checked = checked_samples(names, self.time, self.positions, self.rate, kind="marker",
                                  row_shape=(3,))
        for name, value in zip(("names", "time", "positions", "rate"), checked):
            object.__setattr__(self, name, value)
        if self.units not in UNIT_SCALES:
            raise InvalidParameterError(f"unknown units {self.units!r}; known: "
                                        f"{', '.join(UNIT_SCALES)}")

    def marker(self, name: str) -> np.ndarray:
        """Positions of marker ``name``, (n_frames, 3) [m] (read-only view)."""
        return self.positions[:, self._index(name), :]

    def subset(self, names: Iterable[str]) -> MarkerTrajectories:
        """The trajectories of ``names`` only, in that order."""
        names = tuple(names)
        indices = [self._index(name) for name in names]
        return replace(self, names=names, positions=self.positions[:, indices, :])

    def renamed(self, mapping: Mapping[str, str]) -> MarkerTrajectories:
        """Markers renamed by ``mapping`` (old -> new); names it lacks are kept, and mapping
        entries for markers these trajectories lack are ignored (one lab mapping serves trials
        with different marker sets)."""
        return replace(self, names=tuple(mapping.get(n, n) for n in self.names))

    def frames(self, start: int, stop: int) -> MarkerTrajectories:
        """Frames ``start`` to ``stop - 1`` (0-based), e.g. to trim gaps at the ends."""
        if not 0 <= start < stop <= self.time.size:
            raise InvalidParameterError(f"frames {start}:{stop} outside 0:{self.time.size}")
        return replace(self, time=self.time[start:stop], positions=self.positions[start:stop])

    def gaps(self) -> dict[str, tuple[Gap, ...]]:
        """For every marker, the runs of frames where it is missing (any coordinate NaN)."""
        missing = np.isnan(self.positions).any(axis=2)
        return {name: _runs(missing[:, j]) for j, name in enumerate(self.names)}

    def fill_gaps(self, max_gap_frames: int) -> MarkerTrajectories:
        """Gaps of at most ``max_gap_frames`` frames filled by a cubic spline through the
        marker's valid frames. Longer gaps, and gaps at the start or end (which would need
        extrapolation; trim them with ``frames``), are an error naming marker and frames."""
        if isinstance(max_gap_frames, bool) or not isinstance(max_gap_frames, int) \
                or max_gap_frames < 0:
            raise InvalidParameterError(f"max_gap_frames must be an integer >= 0, "
                                        f"got {max_gap_frames!r}")
        last = self.time.size - 1
        problems = []
        for name, gaps in self.gaps().items():
            for gap in gaps:
                if gap.first_frame == 0 or gap.last_frame == last:
                    problems.append(f"{name} frames {gap.first_frame}-{gap.last_frame} "
                                    f"(at the {'start' if gap.first_frame == 0 else 'end'})")
                elif gap.n_frames > max_gap_frames:
                    problems.append(f"{name} frames {gap.first_frame}-{gap.last_frame} "
                                    f"({gap.n_frames} frames)")
        if problems:
            raise InvalidParameterError(f"cannot fill gaps longer than {max_gap_frames} frames or "
                                        f"at the ends: {'; '.join(problems)}")
        positions = self.positions.copy()
        missing = np.isnan(positions).any(axis=2)
        for j in np.nonzero(missing.any(axis=0))[0]:
            valid = ~missing[:, j]
            spline = CubicSpline(self.time[valid], positions[valid, j, :], axis=0)
            positions[~valid, j, :] = spline(self.time[~valid])
        return replace(self, positions=positions)

    def _index(self, name: str) -> int:
        if name not in self.names:
            raise InvalidParameterError(f"unknown marker {name!r}; known: {', '.join(self.names)}")
        return self.names.index(name)


@dataclass(frozen=True, eq=False)
class FilteredMarkers:
    """Low-passed trajectories and the cut-off used per marker and axis, (n_markers, 3) [Hz]
    (None: not filtered)."""

    trajectories: MarkerTrajectories
    cutoffs: np.ndarray | None


def lowpass_markers(
    trajectories: MarkerTrajectories, cutoff: float | None = None
) -> FilteredMarkers:
    """Zero-phase Butterworth low-pass of every coordinate (SPEC §4); ``cutoff`` [Hz], or None to
    choose it per coordinate by residual analysis. Fill gaps first (``fill_gaps``)."""
    n_frames, n_markers, _ = trajectories.positions.shape
    names = [f"{name} {axis}" for name in trajectories.names for axis in _AXES]
    result = lowpass(trajectories.positions.reshape(n_frames, 3 * n_markers), trajectories.rate,
                     cutoff, names=names)
    filtered = replace(trajectories, positions=result.data.reshape(n_frames, n_markers, 3))
    return FilteredMarkers(filtered, np.reshape(result.cutoffs, (n_markers, 3)))


@dataclass(frozen=True)
class MarkerMapping:
    """A lab's marker set: ``labels`` lab label -> landmark code (renamed on reading);
    ``combinations`` lab label -> {landmark code: weight} (weights sum to 1), a lab marker the
    model matches with that weighted combination of its landmarks."""

    labels: dict[str, str] = field(default_factory=dict)
    combinations: dict[str, dict[str, float]] = field(default_factory=dict)


def read_marker_mapping(path: str | Path) -> MarkerMapping:
    """Read a TOML ``[markers]`` table: ``LabLabel = "CODE"`` or
    ``LabLabel = { CODE = weight, ... }`` with weights summing to 1 (docs/kinematics.md)."""
    path = Path(path)
    document = read_toml(path, "marker mapping")
    table = document.get("markers")
    if not isinstance(table, dict):
        raise InputFileError(f"{path}: no [markers] table (found: "
                             f"{', '.join(document) or 'nothing'})")
    labels, combinations = {}, {}
    for label, value in table.items():
        where = f"{path}: [markers] {label!r}"
        if isinstance(value, str):
            if value not in LANDMARKS:
                raise InputFileError(f"{where} maps to unknown landmark code {value!r}; known: "
                                     f"{', '.join(LANDMARKS)}")
            labels[label] = value
            continue
        if not isinstance(value, dict) or not value:
            raise InputFileError(f"{where} must be a landmark code or a table of landmark "
                                 f"weights, e.g. {{ IJ = 0.5, C7 = 0.5 }}; got {value!r}")
        if label in LANDMARKS:
            raise InputFileError(f"{where}: a combination needs a label of its own, not the "
                                 "landmark code")
        for code, weight in value.items():
            if code not in LANDMARKS:
                raise InputFileError(f"{where}: unknown landmark code {code!r}; known: "
                                     f"{', '.join(LANDMARKS)}")
            if isinstance(weight, bool) or not isinstance(weight, (int, float)) \
                    or not np.isfinite(weight):
                raise InputFileError(f"{where}: weight of {code} must be a number, "
                                     f"got {weight!r}")
        total = sum(value.values())
        if abs(total - 1.0) > 1e-6:
            raise InputFileError(f"{where}: weights sum to {total:g}; they must sum to 1")
        combinations[label] = {code: float(w) for code, w in value.items()}
    targets = list(labels.values())
    for code in sorted({c for c in targets if targets.count(c) > 1}):
        names = ", ".join(repr(k) for k, v in labels.items() if v == code)
        raise InputFileError(f"{path}: [markers] maps several labels ({names}) to landmark "
                             f"code {code!r}")
    return MarkerMapping(labels, combinations)


def marker_definitions(names: Iterable[str], mapping: MarkerMapping | None = None
                       ) -> dict[str, dict[str, float]]:
    """For every marker the model can match: {landmark code: weight}. A landmark code is that
    landmark (weight 1); a combination label of ``mapping`` is its combination; other
    labels are not used."""
    combinations = mapping.combinations if mapping is not None else {}
    return {name: ({name: 1.0} if name in LANDMARKS else dict(combinations[name]))
            for name in names if name in LANDMARKS or name in combinations}


def resolved_landmarks(trajectories: MarkerTrajectories,
                       definitions: Mapping[str, Mapping[str, float]]) -> dict[str, np.ndarray]:
    """Trajectories (n, 3) of the landmarks the markers determine: measured directly, or a
    linear combination of markers (C7 = 2 centijc7 - IJ): landmark c is determined when the
    unit vector e_c lies in the row space of the weight matrix C (markers x landmarks), and
    then x_c = (e_c C⁺) m, the least-squares value."""
    names = [m for m in definitions if m in trajectories.names]
    codes = sorted({c for m in names for c in definitions[m]}, key=LANDMARKS.index)
    weights = np.array([[definitions[m].get(c, 0.0) for c in codes] for m in names])
    rows = np.linalg.pinv(weights)  # (codes, markers)
    positions = trajectories.subset(names).positions
    identity = np.eye(len(codes))
    return {c: np.einsum("m,nmk->nk", rows[i], positions) for i, c in enumerate(codes)
            if np.allclose(rows[i] @ weights, identity[i], atol=1e-9)}


def read_markers(path: str | Path, mapping: MarkerMapping | Mapping[str, str] | None = None
                 ) -> MarkerTrajectories:
    """Read a .trc or .c3d marker file into [m]; rename its labels by ``mapping`` (its
    ``labels``) if given."""
    path = Path(path)
    readers = {".trc": read_trc, ".c3d": read_c3d}
    reader = readers.get(path.suffix.lower())
    if reader is None:
        raise InputFileError(f"{path}: unknown marker file type {path.suffix!r}; "
                             f"known: {', '.join(readers)}")
    trajectories = reader(path)
    if mapping is None:
        return trajectories
    labels = mapping.labels if isinstance(mapping, MarkerMapping) else mapping
    try:
        return trajectories.renamed(labels)
    except InvalidParameterError as exc:
        raise InputFileError(f"{path}: after renaming by the marker mapping: {exc}") from None


def read_trc(path: str | Path) -> MarkerTrajectories:
    """Read a TRC file (tab-separated; DataRate, NumMarkers and Units from its header)."""
    path = Path(path)
    lines = read_lines(path, "TRC file")
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        raise InputFileError(f"{path}, line 1: not a TRC file (expected 'PathFileType' "
                             "and 5 header lines)")
    keys = [s.strip() for s in lines[1].split("\t")]
    values = [s.strip() for s in lines[2].split("\t")]
    header = dict(zip(keys, values, strict=False))
    for key in ("DataRate", "NumMarkers", "Units"):
        if key not in header:
            raise InputFileError(f"{path}, line 2: header has no {key} (found: {', '.join(keys)})")
    try:
        rate = float(header["DataRate"])
        n_markers = int(header["NumMarkers"])
    except ValueError:
        raise InputFileError(f"{path}, line 3: DataRate {header['DataRate']!r} or NumMarkers "
                             f"{header['NumMarkers']!r} is not a number") from None
    scale = _unit_scale(path, "line 3 (Units)", header["Units"])
    names = tuple(s.strip() for s in lines[3].split("\t")[2:] if s.strip())
    if len(names) != n_markers:
        raise InputFileError(f"{path}, line 4: {len(names)} marker names but NumMarkers is "
                             f"{n_markers}")

    n_fields = 2 + 3 * n_markers
    times, rows = [], []
    for number, line in enumerate(lines[5:], start=6):
        if not line.strip():
            continue
        fields = line.split("\t")
        if len(fields) > n_fields and any(f.strip() for f in fields[n_fields:]):
            raise InputFileError(f"{path}, line {number}: {len(fields)} fields, expected "
                                 f"{n_fields} (Frame#, Time, X/Y/Z of {n_markers} markers)")
        fields = fields[:n_fields] + [""] * (n_fields - len(fields))
        try:
            times.append(float(fields[1]))
        except ValueError:
            raise InputFileError(f"{path}, line {number}, column 2 (Time): not a number: "
                                 f"{fields[1]!r}") from None
        row = []
        for column, text in enumerate(fields[2:], start=3):
            try:
                row.append(float(text) if text.strip() else np.nan)
            except ValueError:
                marker, axis = names[(column - 3) // 3], _AXES[(column - 3) % 3]
                raise InputFileError(f"{path}, line {number}, column {column} ({marker} {axis}): "
                                     f"not a number: {text!r}") from None
        rows.append(row)
    steps = np.diff(times)
    if "NumFrames" in header and header["NumFrames"] != str(len(rows)):
        # an edited file whose frames are evenly timed is read as it is (OpenSim does too);
        # a missing run of frames shows as a step of the Time column
        jumps = np.flatnonzero(np.abs(steps - np.median(steps)) > RATE_TOLERANCE / rate) \
            if steps.size else np.zeros(0, dtype=int)
        if jumps.size or not steps.size:
            where = (f"; the Time column jumps from {times[jumps[0]]:g} to "
                     f"{times[jumps[0] + 1]:g} s" if jumps.size else "")
            raise InputFileError(f"{path}, line 3: NumFrames is {header['NumFrames']!r} but the "
                                 f"file has {len(rows)} frames{where} (a truncated or edited "
                                 "file?)")
    if steps.size and np.all(steps > 0) and abs(np.median(steps) * rate - 1) > RATE_TOLERANCE:
        raise InputFileError(f"{path}, line 3: DataRate is {rate:g} Hz but the Time column "
                             f"advances {np.median(steps):g} s per frame "
                             f"({1 / np.median(steps):g} Hz)")
    positions = np.array(rows, dtype=float).reshape(len(rows), n_markers, 3) * scale
    _check_units(path, "line 3 (Units)", header["Units"].strip(), positions)
    try:
        return MarkerTrajectories(names, np.array(times), positions, rate,
                                  header["Units"].strip())
    except InvalidParameterError as exc:
        raise InputFileError(f"{path}: {exc}") from None


def _check_units(path: Path, where: str, units: str, positions: np.ndarray) -> None:
    """An error when the markers' span (median over frames of the largest distance between
    two markers [m]) is outside BODY_SPAN_M, naming the unit the segment lengths suggest."""
    if positions.shape[1] < 2:
        return
    with np.errstate(invalid="ignore"):
        distance = np.linalg.norm(positions[:, :, None] - positions[:, None, :], axis=-1)
    spans = np.nanmax(np.where(np.isnan(distance), -np.inf, distance), axis=(1, 2))
    spans = spans[np.isfinite(spans) & (spans > 0)]
    if not spans.size:
        return
    span = float(np.median(spans))
    lo, hi = BODY_SPAN_M
    if lo <= span <= hi:
        return
    given = UNIT_SCALES[units]
    fits = [u for u, s in UNIT_SCALES.items() if lo <= span / given * s <= hi]
    raise InputFileError(f"{path}, {where}: Units is {units!r} but the markers are {span:.3g} m "
                         f"apart (segment lengths of a person are {lo:g}..{hi:g} m)"
                         + (f"; the segment lengths suggest {' or '.join(fits)}" if fits else ""))


def read_c3d(path: str | Path) -> MarkerTrajectories:
    """Read the POINT data of a C3D file (ezc3d): POINT:LABELS (and LABELS2, ...), POINT:UNITS,
    POINT:RATE. Time starts at the file's first frame, ``first_frame / rate``."""
    path = Path(path)
    c3d, point = open_c3d(path, "POINT", ("LABELS", "UNITS", "RATE"))
    names = tuple(label.strip() for label in _c3d_labels(point))
    rate = float(point["RATE"]["value"][0])
    units = point["UNITS"]["value"][0].strip()
    scale = _unit_scale(path, "parameter POINT:UNITS", units)
    points = c3d["data"]["points"]  # (4, n_markers, n_frames), homogeneous
    if points.shape[1] != len(names):
        raise InputFileError(f"{path}: {points.shape[1]} points but {len(names)} POINT:LABELS")
    positions = np.transpose(points[:3], (2, 1, 0)) * scale
    residuals = c3d["data"]["meta_points"]["residuals"][0].T  # (n_frames, n_markers)
    positions[residuals < 0] = np.nan  # C3D convention for an invalid point
    _check_units(path, "parameter POINT:UNITS", point["UNITS"]["value"][0].strip(), positions)
    first_frame = c3d["header"]["points"]["first_frame"]
    time = (first_frame + np.arange(positions.shape[0])) / rate
    try:
        return MarkerTrajectories(names, time, positions, rate, units)
    except InvalidParameterError as exc:
        raise InputFileError(f"{path}: {exc}") from None


def write_trc(path: str | Path, trajectories: MarkerTrajectories, units: str = "m") -> None:
    """Write a TRC file in ``units`` (m, cm or mm); missing values become empty fields.

    In [m] the numbers are Python's shortest round-trip representation, so read_trc gives back
    the same values bit for bit.
    """
    path = Path(path)
    if units not in UNIT_SCALES:
        raise InvalidParameterError(f"unknown units {units!r}; known: {', '.join(UNIT_SCALES)}")
    n_frames, n_markers, _ = trajectories.positions.shape
    rate = repr(trajectories.rate)
    lines = [
        f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame"
        "\tOrigNumFrames",
        f"{rate}\t{rate}\t{n_frames}\t{n_markers}\t{units}\t{rate}\t1\t{n_frames}",
        "\t".join(["Frame#", "Time", *(f"{name}\t\t" for name in trajectories.names)]),
        "\t".join(["", "", *(f"{a}{k}" for k in range(1, n_markers + 1) for a in "XYZ")]),
        "",
    ]
    values = trajectories.positions.reshape(n_frames, 3 * n_markers)
    if units != "m":
        values = values / UNIT_SCALES[units]
    for frame, (t, row) in enumerate(zip(trajectories.time.tolist(), values.tolist(),
                                         strict=True), start=1):
        cells = ("" if v != v else repr(v) for v in row)  # v != v: NaN
        lines.append("\t".join([str(frame), repr(t), *cells]))
    path.write_text("\n".join(lines) + "\n")


def _runs(missing: np.ndarray) -> tuple[Gap, ...]:
    edges = np.diff(np.concatenate([[0], missing.astype(np.int8), [0]]))
    starts, stops = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    return tuple(Gap(int(a), int(b) - 1) for a, b in zip(starts, stops, strict=True))


def _unit_scale(path: Path, where: str, units: str) -> float:
    scale = UNIT_SCALES.get(units.strip())
    if scale is None:
        raise InputFileError(f"{path}, {where}: unknown length unit {units!r}; "
                             f"known: {', '.join(UNIT_SCALES)}")
    return scale


def _c3d_labels(point: dict) -> list[str]:
    labels = list(point["LABELS"]["value"])
    k = 2
    while f"LABELS{k}" in point:  # C3D stores more than 255 labels in LABELS2, LABELS3, ...
        labels += list(point[f"LABELS{k}"]["value"])
        k += 1
    return labels
