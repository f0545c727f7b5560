"""Zero-phase Butterworth filters and residual analysis for marker and EMG signals (SPEC §4).

SPEC §4 (thesis 4.2.2, 6.2.2): "zero-phase Butterworth low-pass (8th order overall) with the cut-off
chosen by residual analysis (Winter)". A 4th-order Butterworth section is run forward and backward
(``scipy.signal.sosfiltfilt``'s arithmetic, compiled: ``io.sections``): zero phase, 8th-order
roll-off. The cut-off given or reported is the design cut-off of the 4th-order filter, i.e. the -3
dB point of one pass and the -6 dB point of the forward-backward filter (no pass-count correction is
applied). The signal is extended at both ends by one period of the cut-off (at least scipy's default
pad) before filtering: by point reflection ("odd", the default: keeps the slope of kinematic signals
continuous) or by mirror reflection ("even": for rectified EMG, whose end value is a single noisy
sample).

Residual analysis: Winter DA (2009) Biomechanics and Motor Control of Human Movement, 4th ed.,
Wiley, ch. 3. The rms residual R(fc) between a signal and its filtered version is computed over
candidate cut-offs fc; at high fc, where only noise is being removed, R falls on a straight line
whose intercept a at fc = 0 estimates the rms of the noise; the chosen cut-off is where R(fc) = a,
which balances the signal distortion let through against the noise let through.

Signals are 1-D arrays (n_samples,) or 2-D arrays (n_samples, n_signals), one signal per column.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from shoulder_mj.errors import InvalidParameterError

FILTER_ORDER = 4
"""Order of each pass; forward-backward filtering doubles it to 8 (SPEC §4)."""

_MIN_SAMPLES = 3 * (2 * (FILTER_ORDER // 2) + 1) + 1  # > sosfiltfilt's default pad length
_N_CANDIDATES = 150
_LOWEST_CANDIDATE = 1e-3  # [fraction of the Nyquist frequency]
_HIGHEST_CANDIDATE = 0.9  # [fraction of the Nyquist frequency]
_DEFAULT_FIT_BAND = (0.3, 0.6)  # [fraction of the Nyquist frequency]
_PADDINGS = ("odd", "even")


@dataclass(frozen=True, eq=False)
class FilterResult:
    """Filtered signals (same shape as the input) and the cut-off used for each column [Hz]."""

    data: np.ndarray
    cutoffs: tuple[float, ...]
    sampling_rate: float


@dataclass(frozen=True, eq=False)
class ResidualAnalysis:
    """Winter's residual analysis of one signal (SPEC §4).

    candidates: cut-offs tried [Hz], increasing; residuals: rms residual at each [signal units];
    fit_band: cut-off range of the straight-line fit to the noise region [Hz];
    noise_slope [signal units / Hz] and noise_intercept [signal units] of that line;
    cutoff: the chosen cut-off [Hz], where the residual falls to the noise intercept.
    When the residual never exceeds the intercept (no signal above the noise, e.g. a marker held
    still), the lowest candidate is chosen and ``signal_above_noise`` is False.
    """

    candidates: np.ndarray
    residuals: np.ndarray
    fit_band: tuple[float, float]
    noise_slope: float
    noise_intercept: float
    cutoff: float
    signal_above_noise: bool


def residual_analysis(
    signal: np.ndarray,
    sampling_rate: float,
    *,
    fit_band: tuple[float, float] | None = None,
    padding: str = "odd",
    name: str = "signal",
) -> ResidualAnalysis:
    """Residual analysis (Winter, ch. 3) of a 1-D signal sampled at ``sampling_rate`` [Hz].

    fit_band: the cut-off range [Hz] taken as the linear noise region; default 0.3 to 0.6 of the
    Nyquist frequency. padding: as in ``lowpass``. ``name`` labels the signal in messages.
    """
    x = np.asarray(signal, dtype=float)
    if x.ndim != 1:
        raise InvalidParameterError(f"{name}: residual analysis needs a 1-D signal, "
                                    f"got shape {x.shape}")
    return residual_analyses(x[:, None], sampling_rate, fit_band=fit_band, padding=padding,
                             names=[name])[0]


def residual_analyses(
    signals: np.ndarray,
    sampling_rate: float,
    *,
    fit_band: tuple[float, float] | None = None,
    padding: str = "odd",
    names: Sequence[str] | None = None,
) -> list[ResidualAnalysis]:
    """``residual_analysis`` of every column of (n_samples, n_signals) at once: each candidate
    filter is designed once and run over all columns, so the cost is one filter design per
    candidate (150) plus time proportional to the data."""
    x = np.asarray(signals, dtype=float)
    names = [f"column {j}" for j in range(x.shape[1])] if names is None else list(names)
    nyquist = _check_rate(sampling_rate) / 2
    _check_padding(padding)
    for j, name in enumerate(names):
        _check_finite(x[:, j], name)
    _check_length(x.shape[0], names[0] if len(names) == 1 else f"{len(names)} signals")
    low, high = (f * nyquist for f in _DEFAULT_FIT_BAND) if fit_band is None else fit_band
    if not 0 < low < high < _HIGHEST_CANDIDATE * nyquist:
        raise InvalidParameterError(f"fit_band ({low}, {high}) Hz must satisfy 0 < low < high < "
                                    f"{_HIGHEST_CANDIDATE * nyquist:g} Hz (0.9 x Nyquist)")
    candidates = np.geomspace(_LOWEST_CANDIDATE * nyquist, _HIGHEST_CANDIDATE * nyquist,
                              _N_CANDIDATES)
    in_band = (candidates >= low) & (candidates <= high)
    if in_band.sum() < 3:
        raise InvalidParameterError(f"fit_band ({low:g}, {high:g}) Hz is too narrow: it holds "
                                    f"{in_band.sum()} of the candidate cut-offs, need 3")
    all_residuals = np.array([  # (n_candidates, n_signals)
        np.sqrt(np.mean((x - _filter(x, sampling_rate, fc, "lowpass", padding)) ** 2, axis=0))
        for fc in candidates
    ])
    return [_residual_cutoff(candidates, all_residuals[:, j], in_band, (low, high),
                             1e-9 * np.max(np.abs(x[:, j])), name)
            for j, name in enumerate(names)]


def _residual_cutoff(candidates: np.ndarray, residuals: np.ndarray, in_band: np.ndarray,
                     band: tuple[float, float], rounding: float, name: str) -> ResidualAnalysis:
    """Winter's cut-off from one signal's residual curve; ``rounding``: residuals this small
    are floating-point noise."""
    low, high = band
    slope, intercept = np.polyfit(candidates[in_band], residuals[in_band], 1)
    below = np.nonzero(residuals <= intercept + rounding)[0]
    if below.size == 0:
        raise InvalidParameterError(f"{name}: residual analysis found no cut-off: the residual "
                                    f"stays above the noise line's intercept ({intercept:g}, "
                                    f"slope {slope:g} per Hz in {low:g}-{high:g} Hz); "
                                    "give the cut-off or another fit_band")
    first = int(below[0])
    if first == 0:
        cutoff = float(candidates[0])
    else:  # linear interpolation between the candidates that bracket R = a
        f0, f1 = candidates[first - 1], candidates[first]
        r0, r1 = residuals[first - 1], residuals[first]
        cutoff = float(f0 + (r0 - intercept) * (f1 - f0) / (r0 - r1))
    return ResidualAnalysis(candidates, residuals, (float(low), float(high)), float(slope),
                            float(intercept), cutoff, first > 0)


def residual_cutoff(
    signal: np.ndarray, sampling_rate: float, *, fit_band: tuple[float, float] | None = None
) -> float:
    """The cut-off [Hz] chosen by residual analysis for a 1-D signal (see residual_analysis)."""
    return residual_analysis(signal, sampling_rate, fit_band=fit_band).cutoff


def lowpass(
    signals: np.ndarray,
    sampling_rate: float,
    cutoff: float | Sequence[float] | None = None,
    *,
    names: Sequence[str] | None = None,
    interpolate_gaps: bool = False,
    fit_band: tuple[float, float] | None = None,
    padding: str = "odd",
) -> FilterResult:
    """Zero-phase 4th-order Butterworth low-pass, forward and backward (SPEC §4).

    cutoff [Hz]: one for all columns, one per column, or None to choose each column's cut-off by
    residual analysis (with ``fit_band``, see residual_analysis). padding: "odd" (kinematics) or
    "even" (rectified EMG) end extension, see the module docstring. NaN samples are an error naming
    the column and the first NaN; with ``interpolate_gaps`` interior NaN runs are linearly
    interpolated before filtering (and stay filled in the result). ``names`` label the columns
    in messages.
    """
    return _filter_columns(signals, sampling_rate, cutoff, "lowpass", names, interpolate_gaps,
                           fit_band, padding)


def highpass(
    signals: np.ndarray,
    sampling_rate: float,
    cutoff: float | Sequence[float],
    *,
    names: Sequence[str] | None = None,
    interpolate_gaps: bool = False,
) -> FilterResult:
    """Zero-phase 4th-order Butterworth high-pass, forward and backward (SPEC §4).

    cutoff [Hz]: one for all columns or one per column; NaN handling as in ``lowpass``.
    """
    return _filter_columns(signals, sampling_rate, cutoff, "highpass", names, interpolate_gaps,
                           None, "odd")


def _filter_columns(
    signals: np.ndarray,
    sampling_rate: float,
    cutoff: float | Sequence[float] | None,
    kind: str,
    names: Sequence[str] | None,
    interpolate_gaps: bool,
    fit_band: tuple[float, float] | None,
    padding: str,
) -> FilterResult:
    _check_padding(padding)
    x = np.array(signals, dtype=float)  # a copy: the caller's array is not modified
    if x.ndim not in (1, 2):
        raise InvalidParameterError(f"signals must be 1-D (n_samples,) or 2-D "
                                    f"(n_samples, n_signals), got shape {x.shape}")
    n_columns = 1 if x.ndim == 1 else x.shape[1]
    if n_columns == 0:
        raise InvalidParameterError("signals has no columns")
    if names is None:
        names = ["signal"] if x.ndim == 1 else [f"column {j}" for j in range(n_columns)]
    elif len(names) != n_columns:
        raise InvalidParameterError(f"{len(names)} names for {n_columns} signals")
    nyquist = _check_rate(sampling_rate) / 2
    _check_length(x.shape[0], names[0] if n_columns == 1 else f"{n_columns} signals")
    columns = x.reshape(x.shape[0], n_columns)  # a view of the copy
    for j, name in enumerate(names):
        if interpolate_gaps:
            columns[:, j] = _interpolate_gaps(columns[:, j], name)
        _check_finite(columns[:, j], name)

    if cutoff is None:
        cutoffs = [a.cutoff for a in residual_analyses(columns, sampling_rate, fit_band=fit_band,
                                                       padding=padding, names=names)]
    else:
        given = np.atleast_1d(np.asarray(cutoff, dtype=float))
        if given.size == 1:
            given = np.full(n_columns, given[0])
        if given.shape != (n_columns,):
            raise InvalidParameterError(f"{given.size} cut-offs for {n_columns} signals")
        cutoffs = given.tolist()
    for c, name in zip(cutoffs, names, strict=True):
        if not 0 < c < nyquist:
            raise InvalidParameterError(f"{name}: cut-off {c} Hz must lie in (0, {nyquist:g}) Hz "
                                        f"(the Nyquist frequency at {sampling_rate:g} Hz)")
    filtered = np.empty_like(columns)
    for c in set(cutoffs):  # one design per distinct cut-off
        same = [j for j, cj in enumerate(cutoffs) if cj == c]
        filtered[:, same] = _filter(columns[:, same], sampling_rate, c, kind, padding)
    return FilterResult(filtered.reshape(x.shape), tuple(cutoffs), float(sampling_rate))


def _filter(
    x: np.ndarray, sampling_rate: float, cutoff: float, kind: str, padding: str
) -> np.ndarray:
    """Forward-backward filter of x (n_samples,) or (n_samples, n_signals) along axis 0
    (``sections.forward_backward``: scipy's sosfiltfilt, its numbers, compiled)."""
    from shoulder_mj.io.sections import forward_backward  # scipy and numba: only where needed

    sos = _butterworth_sections(cutoff, sampling_rate, kind)
    period = int(np.ceil(sampling_rate / cutoff))  # one period of the cut-off [samples]
    columns = np.asarray(x, dtype=float).reshape(x.shape[0], -1)
    return forward_backward(sos, columns, min(x.shape[0] - 1, max(_MIN_SAMPLES - 1, period)),
                            padding).reshape(x.shape)


def _butterworth_sections(cutoff: float, sampling_rate: float, kind: str) -> np.ndarray:
    """The FILTER_ORDER Butterworth filter as second-order sections, those of
    ``scipy.signal.butter(..., output="sos")`` (the same sections in the same order, equal to
    rounding) from its zeros, poles and gain: one section per conjugate pole pair, the pairs by
    their distance from the origin, the zeros at z = -1 (low-pass) or 1 (high-pass), the gain on
    the first section. scipy's general pairing (``zpk2sos``) costs 0.5 ms a design, most of a
    150-candidate residual analysis's designs."""
    from scipy.signal import butter

    _, poles, gain = butter(FILTER_ORDER, cutoff, btype=kind, fs=sampling_rate, output="zpk")
    upper = poles[poles.imag > 0]
    upper = upper[np.argsort(np.abs(upper))]
    zero = -1.0 if kind == "lowpass" else 1.0
    sections = np.zeros((upper.size, 6))
    sections[:, :4] = [1.0, -2.0 * zero, zero * zero, 1.0]
    sections[:, 4] = -2.0 * upper.real
    sections[:, 5] = np.abs(upper) ** 2
    sections[0, :3] *= gain
    return sections


def _check_padding(padding: str) -> None:
    if padding not in _PADDINGS:
        raise InvalidParameterError(f"unknown padding {padding!r}; known: {', '.join(_PADDINGS)}")


def _check_rate(sampling_rate: float) -> float:
    if not (np.isfinite(sampling_rate) and sampling_rate > 0):
        raise InvalidParameterError(f"sampling rate must be positive and finite, "
                                    f"got {sampling_rate} Hz")
    return float(sampling_rate)


def _check_length(n_samples: int, name: str) -> None:
    if n_samples < _MIN_SAMPLES:
        raise InvalidParameterError(f"{name}: {n_samples} samples; forward-backward filtering "
                                    f"needs at least {_MIN_SAMPLES}")


def _check_finite(x: np.ndarray, name: str) -> None:
    bad = ~np.isfinite(x)
    if bad.any():
        first = int(np.argmax(bad))
        raise InvalidParameterError(f"{name}: {int(bad.sum())} NaN/inf samples, the first at "
                                    f"index {first}; fill the gaps first or pass "
                                    "interpolate_gaps=True")


def _interpolate_gaps(x: np.ndarray, name: str) -> np.ndarray:
    missing = np.isnan(x)
    if not missing.any():
        return x
    valid = np.nonzero(~missing)[0]
    if valid.size == 0:
        raise InvalidParameterError(f"{name}: every sample is NaN")
    if missing[0] or missing[-1]:
        edge = (f"indices 0-{valid[0] - 1}" if missing[0]
                else f"indices {valid[-1] + 1}-{x.size - 1}")
        raise InvalidParameterError(f"{name}: NaN at the {'start' if missing[0] else 'end'} "
                                    f"({edge}) cannot be interpolated; trim the signal")
    filled = x.copy()
    filled[missing] = np.interp(np.nonzero(missing)[0], valid, x[valid])
    return filled
