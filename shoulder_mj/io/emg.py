"""EMG processing: raw EMG -> muscle excitations in [0, 1] (SPEC §4; thesis 6.2.2).

Per channel (thesis 6.2.2, following Winter): zero-phase Butterworth high-pass (8th order
overall), full-wave rectification, zero-phase Butterworth low-pass (cut-off given or chosen by
residual analysis), normalisation by the maximum of the MVC trial processed the same way; then
mean and standard deviation over trials, on a motion's time base.

Readers: C3D analog channels (ezc3d, ANALOG:LABELS and ANALOG:RATE), CSV (a header line
``time,<channel>,...``, then one row per sample), OpenSim .sto/.mot (``time`` + channels) and the
Noraxon text export .exp (header lines ``value<TAB>// what``, among them the
``// Measurement rate``, a blank line, a ``Frame #`` row of channel names, then one tab-separated
row per sample; an export of numbers only needs a NoraxonLayout).
Channels are mapped to muscle groups (names.MUSCLE_GROUPS) by a TOML file: ``[channels]`` then
``"EMG 3" = "deltoid_acromial"`` or ``SA = ["serratus_anterior_middle", ...]`` (one electrode
for several groups); channels it does not name are ignored. Its optional ``[headerless]`` table
(``channels = [...]``, ``rate_hz = ...``) is the layout of header-less Noraxon exports.

Normalisation: by the maximum of an MVC trial's envelope, or without MVC trials by each channel's
peak envelope over all the subject's trials given (stated in the output's header).
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.io.c3d import open_c3d
from shoulder_mj.io.filtering import FilterResult, highpass, lowpass, residual_analysis
from shoulder_mj.io.sampled import checked_samples
from shoulder_mj.io.storage import Storage, read_storage, write_storage
from shoulder_mj.io.textfiles import read_toml
from shoulder_mj.names import MUSCLE_GROUPS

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
    first_line: int | None = None
    """Line of the file holding the first sample (text files: messages name sample lines)."""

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

    def where(self, sample: int) -> str:
        """`source`, line (text files) or sample and time of sample ``sample``, for messages."""
        at = (f"line {self.first_line + sample}" if self.first_line is not None
              else f"sample {sample}")
        return f"{self.source}, {at} (t = {self.time[sample]:.4g} s)"


@dataclass(frozen=True)
class NoraxonLayout:
    """Channels (the columns after ``Frame #``) and rate [Hz] of a Noraxon export without header
    lines (numbers only)."""

    channels: tuple[str, ...]
    rate: float


@dataclass(frozen=True)
class ChannelMap:
    """EMG channel -> muscle groups (one electrode may stand for several groups) and the layout
    of header-less Noraxon exports (None: not given)."""

    groups: Mapping[str, tuple[str, ...]]
    headerless: NoraxonLayout | None = None


@dataclass(frozen=True, eq=False)
class Excitations:
    """Processed EMG per muscle group on one time base (SPEC §4).

    groups: muscle groups (MUSCLE_GROUPS order); time (n_samples,) [s]; mean and std
    (n_samples, n_groups): mean and sample standard deviation over trials of the normalised
    envelopes, each trial clipped to [0, 1] (std is zero for one trial); highpass_hz [Hz];
    lowpass_hz [Hz] per group; peak_before_clipping per group: the largest normalised value
    over all trials before clipping (> 1 means a trial exceeded the MVC); n_trials;
    normalisation: what 1 is (the MVC's maximum, or the peak envelope over the named trials).
    """

    groups: tuple[str, ...]
    time: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    highpass_hz: float
    lowpass_hz: tuple[float, ...]
    peak_before_clipping: tuple[float, ...]
    n_trials: int
    normalisation: str = "MVC"
    """What 1 means: "MVC" or the peak envelope over the trials named."""

    def to_storage(self) -> Storage:
        """Storage ``excitations``: time, one column per group, and ``<group>_std`` columns when
        there are several trials; the header records the processing."""
        columns = ["time", *self.groups]
        blocks = [self.time[:, None], self.mean]
        if self.n_trials > 1:
            columns += [f"{group}_std" for group in self.groups]
            blocks.append(self.std)
        units = ("fraction of MVC maximum" if self.normalisation == "MVC" else
                 "fraction of the channel's peak envelope over the subject's trials, no MVC")
        metadata = {
            "units": f"{units} (dimensionless)",
            "normalisation": self.normalisation,
            "n_trials": str(self.n_trials),
            "highpass_hz": repr(self.highpass_hz),
        }
        for group, cutoff, peak in zip(self.groups, self.lowpass_hz, self.peak_before_clipping,
                                       strict=True):
            metadata[f"lowpass_hz.{group}"] = repr(cutoff)
            metadata[f"peak_before_clipping.{group}"] = repr(peak)
        return Storage(tuple(columns), np.hstack(blocks), False, "excitations", metadata)


def read_channel_mapping(path: str | Path) -> ChannelMap:
    """Read a TOML channel map: ``[channels]`` channel = group or [groups], no group twice; and
    the optional ``[headerless]`` ``channels = [...]``, ``rate_hz = ...``."""
    path = Path(path)
    document = read_toml(path, "channel map")
    table = document.get("channels")
    if not isinstance(table, dict) or not table:
        raise InputFileError(f"{path}: no [channels] table of channel = muscle group(s) (found: "
                             f"{', '.join(document) or 'nothing'})")
    groups: dict[str, tuple[str, ...]] = {}
    for channel, value in table.items():
        names = (value,) if isinstance(value, str) else value
        if not (isinstance(names, (list, tuple)) and names
                and all(isinstance(n, str) for n in names)):
            raise InputFileError(f"{path}: [channels] {channel!r} must map to a muscle group or "
                                 f"a list of them, got {value!r}")
        for name in names:
            if name not in MUSCLE_GROUPS:
                raise InputFileError(f"{path}: [channels] {channel!r} maps to unknown muscle "
                                     f"group {name!r}; known: {', '.join(MUSCLE_GROUPS)}")
            owner = next((c for c, g in groups.items() if name in g), None)
            if owner is not None or names.count(name) > 1:
                raise InputFileError(f"{path}: [channels] maps {name!r} twice (channels "
                                     f"{owner or channel!r} and {channel!r})")
        groups[channel] = tuple(names)
    unknown = sorted(set(document) - {"channels", "headerless"})
    if unknown:
        raise InputFileError(f"{path}: unknown table(s) {', '.join(unknown)}; known: channels, "
                             "headerless")
    return ChannelMap(groups, _headerless_layout(path, document.get("headerless")))


def _headerless_layout(path: Path, table) -> NoraxonLayout | None:
    if table is None:
        return None
    channels, rate = (table.get("channels"), table.get("rate_hz")) if isinstance(table, dict) \
        else (None, None)
    if not (isinstance(channels, list) and channels and all(isinstance(c, str) for c in channels)
            and isinstance(rate, (int, float)) and not isinstance(rate, bool) and rate > 0
            and set(table) == {"channels", "rate_hz"}):
        raise InputFileError(f"{path}: [headerless] must hold exactly channels = [names...] and "
                             f"rate_hz = a positive number, got {table!r}")
    return NoraxonLayout(tuple(channels), float(rate))


def read_emg(path: str | Path, headerless: NoraxonLayout | None = None) -> EmgRecording:
    """Read raw EMG from a .c3d (analog channels), .csv, .sto/.mot or Noraxon .exp file;
    ``headerless``: the layout of a Noraxon export of numbers only."""
    path = Path(path)
    readers = {".c3d": _read_c3d, ".csv": _read_csv, ".sto": _read_sto, ".mot": _read_sto,
               ".exp": _read_noraxon}
    reader = readers.get(path.suffix.lower())
    if reader is None:
        raise InputFileError(f"{path}: unknown EMG file type {path.suffix!r}; "
                             f"known: {', '.join(readers)}")
    return reader(path, headerless) if reader is _read_noraxon else reader(path)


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
    mvc: EmgRecording | None,
    mapping: Mapping[str, str | Sequence[str]],
    time_base: np.ndarray | None = None,
    highpass_hz: float = DEFAULT_HIGHPASS_HZ,
    lowpass_hz: float | None = None,
    *,
    peak_over: Sequence[EmgRecording] = (),
) -> Excitations:
    """Excitations per muscle group from raw trials, normalised by an MVC recording or, with
    ``mvc`` None, by each channel's peak envelope over ``trials`` and ``peak_over`` (the
    subject's other trials) (SPEC §4).

    mapping: channel -> muscle group or groups (an electrode standing for several groups gives
    each the same excitation). lowpass_hz None: each channel's cut-off is the median over the
    trials of the residual-analysis cut-offs of its rectified signal; the same cut-off is used
    for every recording. Every recording must hold one period of the lowest cut-off and finite
    samples of the mapped channels. time_base [s]: the samples to resample onto (linear
    interpolation), e.g. a motion's time; it must lie within every trial. Without it, the first
    trial's samples within the time range common to all trials are used.
    """
    if not trials:
        raise InvalidParameterError("no EMG trials given")
    groups_of = _groups_of_channels(mapping)
    channels = sorted(groups_of, key=lambda c: MUSCLE_GROUPS.index(groups_of[c][0]))
    references = (mvc,) if mvc is not None else tuple(peak_over)
    recordings = (*trials, *(r for r in references if all(r is not t for t in trials)))
    for r in recordings:
        absent = [c for c in channels if c not in r.channels]
        if absent:
            raise InputFileError(f"{r.source}: no EMG of "
                                 f"{', '.join(g for c in absent for g in groups_of[c])} "
                                 f"(channel{'s' if len(absent) > 1 else ''} "
                                 f"{', '.join(map(repr, absent))} of the mapping); channels: "
                                 f"{', '.join(r.channels)}")
        _check_finite_channels(r, channels)
    time = _time_base(trials, time_base)
    raw = [_select(r, channels) for r in recordings]
    for r in recordings:
        _check_duration(r, highpass_hz)
    rectified = [_rectified(x, r.rate, highpass_hz, _labels(r, channels))
                 for x, r in zip(raw, recordings, strict=True)]
    if lowpass_hz is None:
        chosen = [[residual_analysis(x[:, j], r.rate, padding=_ENVELOPE_PADDING, name=label)
                   .cutoff for j, label in enumerate(_labels(r, channels))]
                  for x, r in zip(rectified, trials, strict=False)]
        cutoffs = np.median(np.array(chosen), axis=0).tolist()
    else:
        cutoffs = [float(lowpass_hz)] * len(channels)
    for r in recordings:
        _check_duration(r, min(cutoffs))
    envelopes = [lowpass(x, r.rate, cutoffs, names=_labels(r, channels),
                         padding=_ENVELOPE_PADDING).data
                 for x, r in zip(rectified, recordings, strict=True)]

    if mvc is not None:
        scale_of = [recordings.index(mvc) if mvc in recordings else len(trials)]
        normalisation = "MVC"
    else:
        scale_of = list(range(len(recordings)))
        normalisation = ("peak envelope over " + str(len(recordings)) + " trials: "
                         + ", ".join(Path(r.source).name for r in recordings))
    peak = np.max([envelopes[k].max(axis=0) for k in scale_of], axis=0)
    raw_peak = np.max([np.abs(raw[k]).max(axis=0) for k in scale_of], axis=0)
    for c, top, scale in zip(channels, peak, raw_peak, strict=True):
        if not top > 1e-9 * scale:  # a flat (or constant-offset) channel has no envelope
            where = mvc.source if mvc is not None else "the trials"
            raise InputFileError(f"{where}: {'MVC of ' if mvc is not None else ''}"
                                 f"{', '.join(groups_of[c])} (channel {c!r}) has no envelope "
                                 f"(maximum {top:g}, raw maximum {scale:g}); cannot normalise")
    normalised = np.stack([
        np.column_stack([np.interp(time, r.time, env[:, j]) for j in range(len(channels))])
        / peak
        for env, r in zip(envelopes, trials, strict=False)
    ])  # (n_trials, n_samples, n_channels)
    column = [j for j, c in enumerate(channels) for _ in groups_of[c]]
    normalised = normalised[:, :, column]
    clipped = np.clip(normalised, 0.0, 1.0)
    n_trials = len(trials)
    std = clipped.std(axis=0, ddof=1) if n_trials > 1 else np.zeros_like(clipped[0])
    groups = tuple(g for c in channels for g in groups_of[c])
    return Excitations(groups, time, clipped.mean(axis=0), std, float(highpass_hz),
                       tuple(cutoffs[j] for j in column),
                       tuple(normalised.max(axis=(0, 1)).tolist()), n_trials, normalisation)


def process_emg_files(
    raw_paths: list[Path],
    mvc_path: Path | None,
    mapping_path: Path,
    out_path: Path,
    time_base: np.ndarray | None = None,
    highpass_hz: float = DEFAULT_HIGHPASS_HZ,
    lowpass_hz: float | None = None,
    peak_over: Sequence[Path] = (),
) -> Storage:
    """Read raw EMG trials, the MVC trial (or, without it, the ``peak_over`` trials that
    normalise with the raw ones) and the channel map, process them (process_emg) and write
    ``out_path`` (e.g. excitations.sto) once every input is read and valid."""
    if (mvc_path is None) == (not peak_over):
        raise InvalidParameterError("normalise either by an MVC trial or by the peak envelope "
                                    "over the subject's trials (peak_over), one of the two")
    mapping = read_channel_mapping(mapping_path)
    trials = [read_emg(p, mapping.headerless) for p in raw_paths]
    given = {Path(p).resolve() for p in raw_paths}
    others = [read_emg(p, mapping.headerless) for p in dict.fromkeys(peak_over)
              if Path(p).resolve() not in given]
    mvc = None if mvc_path is None else read_emg(mvc_path, mapping.headerless)
    excitations = process_emg(trials, mvc, mapping.groups, time_base, highpass_hz, lowpass_hz,
                              peak_over=others)
    storage = excitations.to_storage()
    Path(out_path).parent.mkdir(parents=True, exist_ok=True)
    write_storage(out_path, storage)
    return storage


def _groups_of_channels(mapping: Mapping[str, str | Sequence[str]]) -> dict[str, tuple[str, ...]]:
    """channel -> groups, each a known muscle group named by one channel only."""
    groups_of = {c: (g,) if isinstance(g, str) else tuple(g) for c, g in mapping.items()}
    if not groups_of:
        raise InvalidParameterError("the channel mapping names no channel")
    seen: dict[str, str] = {}
    for channel, groups in groups_of.items():
        for group in groups:
            if group not in MUSCLE_GROUPS:
                raise InvalidParameterError(f"channel {channel!r} maps to unknown muscle group "
                                            f"{group!r}; known: {', '.join(MUSCLE_GROUPS)}")
            if group in seen:
                raise InvalidParameterError(f"channels {seen[group]!r} and {channel!r} both map "
                                            f"to {group!r}")
            seen[group] = channel
    return groups_of


def _check_finite_channels(recording: EmgRecording, channels: Sequence[str]) -> None:
    """Raise naming the file, line and channel of the first run of NaN/inf samples."""
    for c in channels:
        bad = ~np.isfinite(recording.channel(c))
        if bad.any():
            first = int(np.argmax(bad))
            length = int(np.argmin(bad[first:])) or int(bad[first:].size)
            raise InputFileError(f"{recording.where(first)}, channel {c!r}: {length} NaN/inf "
                                 f"sample(s) in a row ({int(bad.sum())} in all); fill or cut "
                                 "them first")


def _check_duration(recording: EmgRecording, cutoff: float) -> None:
    """Raise when ``recording`` is shorter than one period of a filter cut-off [Hz]."""
    needed = int(np.ceil(recording.rate / cutoff))
    if recording.time.size < needed:
        raise InputFileError(f"{recording.source}: {recording.time.size} samples "
                             f"({recording.time.size / recording.rate:.3g} s) is shorter than "
                             f"one period of the {cutoff:g} Hz filter ({needed} samples)")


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
    values, numbers = [], []
    for number, fields in enumerate(rows[1:], start=2):
        if not any(f.strip() for f in fields):
            continue
        numbers.append(number)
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
    return _recording(path, tuple(header[1:]), table[:, 0], table[:, 1:], None,
                      _first_line(numbers))


def _read_noraxon(path: Path, headerless: NoraxonLayout | None) -> EmgRecording:
    """Noraxon text export: header lines ``value<TAB>// what`` (one the ``// Measurement rate``
    [Hz]), a blank line, ``Frame #`` and the channel names, then rows of the frame number and
    one value per channel, tab-separated (a trailing tab allowed); or rows alone (headerless)."""
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"{path}: cannot read Noraxon EMG file: {exc}") from exc
    first = next((k for k, line in enumerate(lines) if line.strip()), None)
    if first is None:
        raise InputFileError(f"{path}: empty EMG file")
    if _numbers(lines[first]) is not None:
        if headerless is None:
            raise InputFileError(f"{path}, line {first + 1}: numbers without a Noraxon header "
                                 "(no channel names, no rate); give them as [headerless] "
                                 "channels = [...] and rate_hz in the channel map")
        channels, rate, start = headerless.channels, headerless.rate, first
    else:
        names = next((k for k, line in enumerate(lines) if line.startswith("Frame #")), None)
        if names is None:
            raise InputFileError(f"{path}: no 'Frame #' row of channel names (a Noraxon export "
                                 f"has header lines, a blank line, then 'Frame #' and the "
                                 f"channels)")
        channels = tuple(c.strip() for c in lines[names].rstrip("\t").split("\t")[1:])
        rate = _noraxon_rate(path, lines[:names])
        start = names + 1
    values, numbers = [], []
    for k in range(start, len(lines)):
        if not lines[k].strip():
            continue
        numbers.append(k + 1)
        row = _numbers(lines[k])
        if row is None or len(row) != len(channels) + 1:
            raise InputFileError(f"{path}, line {k + 1}: expected the frame number and "
                                 f"{len(channels)} numbers (channels {', '.join(channels)}), "
                                 f"got {lines[k][:60]!r}")
        values.append(row)
    if not values:
        raise InputFileError(f"{path}: no samples after line {start}")
    table = np.array(values)
    frames = table[:, 0]
    jumps = np.flatnonzero(np.diff(frames) != 1)
    if jumps.size:
        raise InputFileError(f"{path}, line {numbers[int(jumps[0]) + 1]}: frame "
                             f"{frames[jumps[0] + 1]:g} follows frame {frames[jumps[0]]:g} "
                             "(frames must count up by one)")
    try:
        return EmgRecording(channels, frames / rate, table[:, 1:], rate, str(path),
                            _first_line(numbers))
    except InvalidParameterError as exc:
        raise InputFileError(str(exc)) from None


def _numbers(line: str) -> list[float] | None:
    """The tab-separated numbers of a line (a trailing tab allowed), or None if any is not."""
    try:
        return [float(f) for f in line.rstrip("\t ").split("\t")]
    except ValueError:
        return None


def _noraxon_rate(path: Path, header: Sequence[str]) -> float:
    for k, line in enumerate(header):
        value, _, what = line.partition("//")
        if what.strip().lower() == "measurement rate":
            try:
                rate = float(value)
            except ValueError:
                rate = float("nan")
            if not (np.isfinite(rate) and rate > 0):
                raise InputFileError(f"{path}, line {k + 1}: measurement rate {value.strip()!r} "
                                     "is not a positive number")
            return rate
    raise InputFileError(f"{path}: no '// Measurement rate' line among the {len(header)} header "
                         "lines")


def _read_sto(path: Path) -> EmgRecording:
    storage = read_storage(path)
    if "time" not in storage.columns:
        raise InputFileError(f"{path}: no 'time' column; columns: {', '.join(storage.columns)}")
    channels = tuple(c for c in storage.columns if c != "time")
    if not channels:
        raise InputFileError(f"{path}: no EMG channels besides 'time'")
    data = np.column_stack([storage.column(c) for c in channels])
    return _recording(path, channels, storage.time, data, None)


def _first_line(numbers: Sequence[int]) -> int | None:
    """The line of the first sample when the samples fill consecutive lines, else None."""
    return numbers[0] if numbers and numbers[-1] - numbers[0] == len(numbers) - 1 else None


def _recording(
    path: Path, channels: tuple[str, ...], time: np.ndarray, data: np.ndarray, rate: float | None,
    first_line: int | None = None,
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
        return EmgRecording(channels, time, data, rate, str(path), first_line)
    except InvalidParameterError as exc:
        raise InputFileError(str(exc)) from None
