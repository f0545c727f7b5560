"""EMG processing: raw EMG -> muscle excitations in [0, 1] (SPEC §4; thesis 6.2.2).

Per channel (thesis 6.2.2, following Winter): zero-phase Butterworth high-pass (8th order
overall), full-wave rectification, zero-phase Butterworth low-pass (cut-off given or chosen by
residual analysis), normalisation by the maximum of the MVC trial processed the same way; then
mean and standard deviation over trials, on a motion's time base.

Readers: C3D analog channels (ezc3d, ANALOG:LABELS and ANALOG:RATE), CSV (a header line
``time,<channel>,...``, then one row per sample) and OpenSim .sto/.mot (``time`` + channels).
Channels are mapped to muscle groups (names.MUSCLE_GROUPS) by a TOML file:
``[channels]`` then ``"EMG 3" = "deltoid_acromial"``; channels it does not name are ignored.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.io.c3d import open_c3d
from shoulder_mj.io.sampled import checked_samples
from shoulder_mj.io.filtering import FilterResult, highpass, lowpass, residual_analysis
from shoulder_mj.names import MUSCLE_GROUPS
from shoulder_mj.io.textfiles import read_name_mapping
from shoulder_mj.io.storage import Storage, read_storage, write_storage

DEFAULT_HIGHPASS_HZ = 30.0
"""High-pass cut-off [Hz]: removes movement artefact and most ECG contamination of trunk and
shoulder muscles (Drake & Callaghan 2006, J Electromyogr Kinesiol 16:175-187); 20 Hz is the
other common choice."""

_TIME_TOLERANCE = 1e-9  # [s] slack when comparing time ranges
_ENVELOPE_PADDING = "even"  # mirror end extension: rectified EMG ends on one noisy sample


@dataclass(frozen=True, eq=False)
class EmgRecording:
    """Raw EMG of one trial: channels, time (n_samples,) [s], data (n_samples, n_channels) in the
    recorded units (e.g. V), rate [Hz]; ``source`` (e.g. the file name) labels it in messages."""

    channels: tuple[str, ...]
    time: np.ndarray
    data: np.ndarray
    rate: float
    source: str

    def __post_init__(self) -> None:
        checked = checked_samples(self.channels, self.time, self.data, self.rate,
                                  kind="channel", row_shape=(), min_samples=2,
                                  where=self.source)
        for name, value in zip(("channels", "time", "data", "rate"), checked):
            object.__setattr__(self, name, value)

    def channel(self, name: str) -> np.ndarray:
        """Samples of channel ``name`` (read-only view)."""
        if name not in self.channels:
            raise InputFileError(f"{self.source}: no EMG channel {name!r}; known: "
                                 f"{', '.join(self.channels)}")
        return self.data[:, self.channels.index(name)]


@dataclass(frozen=True, eq=False)
class Excitations:
    """Processed EMG per muscle group on one time base (SPEC §4).

    groups: muscle groups (MUSCLE_GROUPS order); time (n_samples,) [s]; mean and std
    (n_samples, n_groups): mean and sample standard deviation over trials of the normalised
    envelopes, each trial clipped to [0, 1] (std is zero for one trial); highpass_hz [Hz];
    lowpass_hz [Hz] per group; peak_before_clipping per group: the largest normalised value
    over all trials before clipping (> 1 means a trial exceeded the MVC); n_trials.
    """

    groups: tuple[str, ...]
    time: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    highpass_hz: float
    lowpass_hz: tuple[float, ...]
    peak_before_clipping: tuple[float, ...]
    n_trials: int

    def to_storage(self) -> Storage:
        """Storage ``excitations``: time, one column per group, and ``<group>_std`` columns when
        there are several trials; the header records the processing."""
        columns = ["time", *self.groups]
        blocks = [self.time[:, None], self.mean]
        if self.n_trials > 1:
            columns += [f"{group}_std" for group in self.groups]
            blocks.append(self.std)
        metadata = {
            "units": "fraction of MVC maximum (dimensionless)",
            "n_trials": str(self.n_trials),
            "highpass_hz": repr(self.highpass_hz),
        }
        for group, cutoff, peak in zip(self.groups, self.lowpass_hz, self.peak_before_clipping,
                                       strict=True):
            metadata[f"lowpass_hz.{group}"] = repr(cutoff)
            metadata[f"peak_before_clipping.{group}"] = repr(peak)
        return Storage(tuple(columns), np.hstack(blocks), False, "excitations", metadata)


def read_channel_mapping(path: str | Path) -> dict[str, str]:
    """Read a TOML mapping ``[channels] "EMG 3" = "deltoid_acromial"`` (channel -> group)."""
    return read_name_mapping(path, "channels", MUSCLE_GROUPS, "muscle group")


def read_emg(path: str | Path) -> EmgRecording:
    """Read raw EMG from a .c3d (analog channels), .csv or .sto/.mot file."""
    path = Path(path)
    readers = {".c3d": _read_c3d, ".csv": _read_csv, ".sto": _read_sto, ".mot": _read_sto}
    reader = readers.get(path.suffix.lower())
    if reader is None:
        raise InputFileError(f"{path}: unknown EMG file type {path.suffix!r}; "
                             f"known: {', '.join(readers)}")
    return reader(path)


def envelope(
    data: np.ndarray,
    rate: float,
    highpass_hz: float,
    lowpass_hz: float | Sequence[float] | None,
    *,
    names: Sequence[str] | None = None,
) -> FilterResult:
    """Linear envelope of raw EMG (n_samples,) or (n_samples, n_channels) at ``rate`` [Hz]:
    zero-phase high-pass, full-wave rectification, zero-phase low-pass with mirror ("even") end
    padding (SPEC §4). ``lowpass_hz`` None chooses each channel's cut-off by residual analysis of
    the rectified signal."""
    return lowpass(_rectified(data, rate, highpass_hz, names), rate, lowpass_hz, names=names,
                   padding=_ENVELOPE_PADDING)


def process_emg(
    trials: Sequence[EmgRecording],
    mvc: EmgRecording,
    mapping: Mapping[str, str],
    time_base: np.ndarray | None = None,
    highpass_hz: float = DEFAULT_HIGHPASS_HZ,
    lowpass_hz: float | None = None,
) -> Excitations:
    """Excitations per muscle group from raw trials and an MVC recording (SPEC §4).

    mapping: channel -> muscle group. lowpass_hz None: each channel's cut-off is the median over
    the trials of the residual-analysis cut-offs of its rectified signal; the same cut-off is
    used for every trial and for the MVC. time_base [s]: the samples to resample onto (linear
    interpolation), e.g. a motion's time; it must lie within every trial. Without it, the first
    trial's samples within the time range common to all trials are used.
    """
    if not trials:
        raise InvalidParameterError("no EMG trials given")
    for channel, group in mapping.items():
        if group not in MUSCLE_GROUPS:
            raise InvalidParameterError(f"channel {channel!r} maps to unknown muscle group "
                                        f"{group!r}; known: {', '.join(MUSCLE_GROUPS)}")
    channels = sorted(mapping, key=lambda c: MUSCLE_GROUPS.index(mapping[c]))
    if not channels:
        raise InvalidParameterError("the channel mapping names no channel")
    for a, b in zip(channels, channels[1:], strict=False):
        if mapping[a] == mapping[b]:
            raise InvalidParameterError(f"channels {a!r} and {b!r} both map to {mapping[a]!r}")
    recordings = (*trials, mvc)
    for r in recordings:
        absent = [c for c in channels if c not in r.channels]
        if absent:
            raise InputFileError(f"{r.source}: no EMG of {', '.join(mapping[c] for c in absent)} "
                                 f"(channel{'s' if len(absent) > 1 else ''} "
                                 f"{', '.join(map(repr, absent))} of the mapping); channels: "
                                 f"{', '.join(r.channels)}")
    time = _time_base(trials, time_base)
    raw = [_select(r, channels) for r in recordings]
    rectified = [_rectified(x, r.rate, highpass_hz, _labels(r, channels))
                 for x, r in zip(raw, recordings, strict=True)]
    if lowpass_hz is None:
        chosen = [[residual_analysis(x[:, j], r.rate, padding=_ENVELOPE_PADDING, name=label)
                   .cutoff for j, label in enumerate(_labels(r, channels))]
                  for x, r in zip(rectified[:-1], trials, strict=True)]
        cutoffs = np.median(np.array(chosen), axis=0).tolist()
    else:
        cutoffs = [float(lowpass_hz)] * len(channels)
    envelopes = [lowpass(x, r.rate, cutoffs, names=_labels(r, channels),
                         padding=_ENVELOPE_PADDING).data
                 for x, r in zip(rectified, recordings, strict=True)]

    mvc_max = envelopes[-1].max(axis=0)
    for c, peak, scale in zip(channels, mvc_max, np.abs(raw[-1]).max(axis=0), strict=True):
        if not peak > 1e-9 * scale:  # a flat (or constant-offset) channel has no envelope
            raise InputFileError(f"{mvc.source}: MVC of {mapping[c]} (channel {c!r}) has no "
                                 f"envelope (maximum "
                                 f"{peak:g}, raw maximum {scale:g}); cannot normalise")
    normalised = np.stack([
        np.column_stack([np.interp(time, r.time, env[:, j]) for j in range(len(channels))])
        / mvc_max
        for env, r in zip(envelopes[:-1], trials, strict=True)
    ])  # (n_trials, n_samples, n_groups)
    clipped = np.clip(normalised, 0.0, 1.0)
    n_trials = len(trials)
    std = clipped.std(axis=0, ddof=1) if n_trials > 1 else np.zeros_like(clipped[0])
    groups = tuple(mapping[c] for c in channels)
    return Excitations(groups, time, clipped.mean(axis=0), std, float(highpass_hz),
                       tuple(cutoffs), tuple(normalised.max(axis=(0, 1)).tolist()), n_trials)


def process_emg_files(
    raw_paths: list[Path],
    mvc_path: Path,
    mapping_path: Path,
    out_path: Path,
    time_base: np.ndarray | None = None,
    highpass_hz: float = DEFAULT_HIGHPASS_HZ,
    lowpass_hz: float | None = None,
) -> Storage:
    """Read raw EMG trials, the MVC trial and the channel mapping, process them (process_emg)
    and write ``out_path`` (e.g. excitations.sto). Returns the written storage."""
    mapping = read_channel_mapping(mapping_path)
    trials = [read_emg(p) for p in raw_paths]
    excitations = process_emg(trials, read_emg(mvc_path), mapping, time_base, highpass_hz,
                              lowpass_hz)
    storage = excitations.to_storage()
    Path(out_path).parent.mkdir(parents=True, exist_ok=True)
    write_storage(out_path, storage)
    return storage


def _rectified(
    data: np.ndarray, rate: float, highpass_hz: float, names: Sequence[str] | None
) -> np.ndarray:
    return np.abs(highpass(data, rate, highpass_hz, names=names).data)


def _select(recording: EmgRecording, channels: Sequence[str]) -> np.ndarray:
    return np.column_stack([recording.channel(c) for c in channels])


def _labels(recording: EmgRecording, channels: Sequence[str]) -> list[str]:
    return [f"{recording.source}: channel {c!r}" for c in channels]


def _time_base(trials: Sequence[EmgRecording], time_base: np.ndarray | None) -> np.ndarray:
    if time_base is None:
        start = max(r.time[0] for r in trials)
        stop = min(r.time[-1] for r in trials)
        first = trials[0].time
        time = first[(first >= start - _TIME_TOLERANCE) & (first <= stop + _TIME_TOLERANCE)]
        if time.size < 2:
            raise InvalidParameterError("the EMG trials share no common time range: "
                                        + "; ".join(_time_range(r) for r in trials))
        return time
    time = np.array(time_base, dtype=float)
    if time.ndim != 1 or time.size < 1 or not np.all(np.isfinite(time)) \
            or np.any(np.diff(time) <= 0):
        raise InvalidParameterError("time_base must be a 1-D, finite, strictly increasing array")
    for r in trials:
        if time[0] < r.time[0] - _TIME_TOLERANCE or time[-1] > r.time[-1] + _TIME_TOLERANCE:
            raise InvalidParameterError(f"time_base {time[0]:g}-{time[-1]:g} s lies outside "
                                        f"the EMG recording {_time_range(r)}")
    return time


def _time_range(recording: EmgRecording) -> str:
    return f"{recording.source} ({recording.time[0]:g}-{recording.time[-1]:g} s)"


def _read_c3d(path: Path) -> EmgRecording:
    c3d, analog = open_c3d(path, "ANALOG", ("LABELS", "RATE"))
    labels = list(analog["LABELS"]["value"])
    k = 2
    while f"LABELS{k}" in analog:  # C3D stores more than 255 labels in LABELS2, LABELS3, ...
        labels += list(analog[f"LABELS{k}"]["value"])
        k += 1
    data = c3d["data"]["analogs"][0].T  # (n_samples, n_channels), scaled by ezc3d
    if data.shape[1] != len(labels):
        raise InputFileError(f"{path}: {data.shape[1]} analog channels but {len(labels)} "
                             "ANALOG:LABELS")
    rate = float(analog["RATE"]["value"][0])
    time = (c3d["header"]["analogs"]["first_frame"] + np.arange(data.shape[0])) / rate
    return _recording(path, tuple(label.strip() for label in labels), time, data, rate)


def _read_csv(path: Path) -> EmgRecording:
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"{path}: cannot read CSV file: {exc}") from exc
    if not lines:
        raise InputFileError(f"{path}: empty CSV file")
    delimiter = next((d for d in (",", "\t", ";") if d in lines[0]), ",")
    rows = list(csv.reader(lines, delimiter=delimiter))
    header = [s.strip() for s in rows[0]]
    if header[0].lower() != "time":
        raise InputFileError(f"{path}, line 1, column 1: expected 'time', got {header[0]!r} "
                             "(the header must be time, then one label per channel)")
    values = []
    for number, fields in enumerate(rows[1:], start=2):
        if not any(f.strip() for f in fields):
            continue
        if len(fields) != len(header):
            raise InputFileError(f"{path}, line {number}: {len(fields)} fields, expected "
                                 f"{len(header)} (one per header label)")
        row = []
        for column, text in enumerate(fields):
            try:
                row.append(float(text))
            except ValueError:
                raise InputFileError(f"{path}, line {number}, column {column + 1} "
                                     f"({header[column]}): not a number: {text!r}") from None
        values.append(row)
    table = np.array(values, dtype=float).reshape(len(values), len(header))
    return _recording(path, tuple(header[1:]), table[:, 0], table[:, 1:], None)


def _read_sto(path: Path) -> EmgRecording:
    storage = read_storage(path)
    if "time" not in storage.columns:
        raise InputFileError(f"{path}: no 'time' column; columns: {', '.join(storage.columns)}")
    channels = tuple(c for c in storage.columns if c != "time")
    if not channels:
        raise InputFileError(f"{path}: no EMG channels besides 'time'")
    data = np.column_stack([storage.column(c) for c in channels])
    return _recording(path, channels, storage.time, data, None)


def _recording(
    path: Path, channels: tuple[str, ...], time: np.ndarray, data: np.ndarray, rate: float | None
) -> EmgRecording:
    """An EmgRecording from a file; without a stated rate, the time column must be uniform."""
    if rate is None:
        duration = time[-1] - time[0] if time.size >= 2 else 0.0
        if not duration > 0:
            raise InputFileError(f"{path}: time must increase over at least 2 samples")
        rate = (time.size - 1) / duration
        off_grid = np.abs(time - (time[0] + np.arange(time.size) / rate)) > 0.1 / rate
        if off_grid.any():
            k = int(np.argmax(off_grid))
            raise InputFileError(f"{path}: time is not uniformly sampled (sample {k}, "
                                 f"time {time[k]:g} s, is off the grid of the mean rate)")
    try:
        return EmgRecording(channels, time, data, rate, str(path))
    except InvalidParameterError as exc:
        raise InputFileError(str(exc)) from None
