"""Tests of shoulder_mj.io.filtering: zero-phase Butterworth filters and residual analysis."""

import numpy as np
import pytest
from scipy.signal import butter, sosfilt

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.io.filtering import highpass, lowpass, residual_analysis, residual_cutoff

RATE = 100.0  # [Hz]


def _motion(t: np.ndarray) -> np.ndarray:
    """A smooth marker-like signal [m]: sines at 0.4, 1.1 and 2.5 Hz."""
    return (0.05 * np.sin(2 * np.pi * 0.4 * t) + 0.025 * np.sin(2 * np.pi * 1.1 * t + 1)
            + 0.016 * np.sin(2 * np.pi * 2.5 * t + 2))


def _steady_gain(frequency: float, cutoff: float, kind: str) -> float:
    t = np.arange(0, 20, 1 / RATE)
    x = np.sin(2 * np.pi * frequency * t)
    y = (lowpass if kind == "low" else highpass)(x, RATE, cutoff).data
    middle = slice(t.size // 4, 3 * t.size // 4)  # away from the edges; whole periods
    return float(np.sqrt(2 * np.mean(y[middle] ** 2)))  # amplitude of the output sine


def test_lowpass_gain_of_the_forward_backward_filter():
    # |H|^2 of a 4th-order Butterworth: 1 / (1 + (f / fc)^8); -6 dB (0.5) at the cut-off.
    for ratio in (0.25, 1.0, 2.0):
        assert _steady_gain(ratio * 5.0, 5.0, "low") == pytest.approx(1 / (1 + ratio**8), abs=2e-3)


def test_highpass_gain_of_the_forward_backward_filter():
    for ratio in (0.5, 1.0, 4.0):
        assert _steady_gain(ratio * 5.0, 5.0, "high") == pytest.approx(
            1 / (1 + ratio**-8), abs=2e-3)


def test_lowpass_is_zero_phase():
    rng = np.random.default_rng(4)
    t = np.arange(0, 4, 1 / RATE)
    pulse = np.exp(-(((t - 2.0) / 0.15) ** 2))
    noisy = pulse + rng.normal(0, 0.02, t.size)
    filtered = lowpass(noisy, RATE, 6.0).data
    assert t[np.argmax(filtered)] == pytest.approx(2.0, abs=1 / RATE)
    one_pass = sosfilt(butter(4, 6.0, fs=RATE, output="sos"), noisy)  # a causal filter lags
    assert t[np.argmax(one_pass)] - 2.0 > 3 / RATE


def test_residual_analysis_picks_a_sensible_cutoff_and_the_noise_level():
    rng = np.random.default_rng(5)
    t = np.arange(0, 10, 1 / RATE)
    clean = _motion(t)
    sigma = 1e-3  # [m]
    noisy = clean + rng.normal(0, sigma, t.size)
    analysis = residual_analysis(noisy, RATE)
    assert 3.0 < analysis.cutoff < 8.0  # above the 2.5 Hz content, well below Nyquist
    assert analysis.signal_above_noise
    assert analysis.noise_intercept == pytest.approx(sigma, rel=0.2)  # rms of the noise
    assert analysis.noise_slope < 0
    assert residual_cutoff(noisy, RATE) == analysis.cutoff
    error = np.sqrt(np.mean((lowpass(noisy, RATE).data - clean) ** 2))
    assert error < 0.6 * sigma  # the chosen filter removes most of the noise


def test_more_noise_gives_a_lower_cutoff():
    rng = np.random.default_rng(6)
    t = np.arange(0, 10, 1 / RATE)
    white = rng.normal(size=t.size)
    cutoffs = [residual_cutoff(_motion(t) + sigma * white, RATE) for sigma in (2e-4, 1e-3, 5e-3)]
    assert cutoffs[0] > cutoffs[1] > cutoffs[2]


def test_constant_signal_has_no_signal_above_noise():
    analysis = residual_analysis(np.full(200, 0.3), RATE)
    assert not analysis.signal_above_noise
    assert analysis.cutoff == analysis.candidates[0]


def test_two_dimensional_input_reports_one_cutoff_per_column():
    rng = np.random.default_rng(7)
    t = np.arange(0, 10, 1 / RATE)
    signals = np.column_stack([_motion(t) + rng.normal(0, 1e-3, t.size),
                               _motion(2 * t) + rng.normal(0, 1e-3, t.size)])
    before = signals.copy()
    result = lowpass(signals, RATE)
    np.testing.assert_array_equal(signals, before)  # input not modified
    assert result.data.shape == signals.shape and result.sampling_rate == RATE
    assert len(result.cutoffs) == 2
    # the columns are filtered together: equal to a column alone up to rounding (3e-15 Hz seen)
    assert result.cutoffs[0] == pytest.approx(residual_cutoff(signals[:, 0], RATE), rel=1e-12)
    assert result.cutoffs[1] > result.cutoffs[0]  # twice as fast
    given = lowpass(signals, RATE, [4.0, 7.0])
    assert given.cutoffs == (4.0, 7.0)
    np.testing.assert_allclose(given.data[:, 1], lowpass(signals[:, 1], RATE, 7.0).data,
                               rtol=0, atol=1e-15)
    assert lowpass(signals[:, 0], RATE, 5.0).data.shape == (t.size,)


def test_nan_is_an_error_naming_the_column_and_first_index():
    x = np.zeros((100, 2))
    x[[40, 41, 70], 1] = np.nan
    with pytest.raises(InvalidParameterError, match="AC y: 3 NaN/inf samples, the first at "
                                                    "index 40"):
        lowpass(x, RATE, 5.0, names=["AC x", "AC y"])
    with pytest.raises(InvalidParameterError, match="column 1: 3 NaN"):
        highpass(x, RATE, 5.0)


def test_interpolate_gaps_fills_interior_gaps_only():
    t = np.arange(0, 4, 1 / RATE)
    x = np.sin(2 * np.pi * 0.5 * t)
    gappy = x.copy()
    gappy[100:104] = np.nan
    filled = lowpass(gappy, RATE, 10.0, interpolate_gaps=True).data
    assert np.all(np.isfinite(filled))
    np.testing.assert_allclose(filled[100:104], x[100:104], atol=1e-3)
    gappy[:3] = np.nan
    with pytest.raises(InvalidParameterError, match=r"signal: NaN at the start \(indices 0-2\)"):
        lowpass(gappy, RATE, 10.0, interpolate_gaps=True)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda x: lowpass(x, RATE, 50.0), r"cut-off 50.0 Hz must lie in \(0, 50\) Hz"),
        (lambda x: lowpass(x, RATE, [1.0, 2.0]), "2 cut-offs for 1 signals"),
        (lambda x: highpass(x, 0.0, 5.0), "sampling rate must be positive"),
        (lambda x: lowpass(x[:10], RATE, 5.0), "10 samples; forward-backward filtering needs"),
        (lambda x: lowpass(x, RATE, names=["a", "b"]), "2 names for 1 signals"),
        (lambda x: residual_analysis(x, RATE, fit_band=(30.0, 20.0)), "fit_band"),
        (lambda x: residual_analysis(x, RATE, fit_band=(20.0, 20.5)), "too narrow"),
        (lambda x: lowpass(np.zeros((200, 2, 2)), RATE, 5.0), "must be 1-D"),
    ],
)
def test_bad_arguments_are_named(call, message):
    with pytest.raises(InvalidParameterError, match=message):
        call(np.sin(np.arange(200) / 10))


def test_butterworth_sections_are_scipys():
    """The filter's own second-order sections (no zpk2sos) are scipy's butter(..., "sos"):
    same sections, same order, equal to rounding, for low- and high-pass over the residual
    analysis's range of cut-offs at marker and EMG rates."""
    from shoulder_mj.io.filtering import FILTER_ORDER, _butterworth_sections

    for kind in ("lowpass", "highpass"):
        for rate in (100.0, 1000.0):
            for cutoff in np.geomspace(1e-3 * rate / 2, 0.9 * rate / 2, 40):
                expected = butter(FILTER_ORDER, cutoff, btype=kind, fs=rate, output="sos")
                np.testing.assert_allclose(_butterworth_sections(cutoff, rate, kind), expected,
                                           rtol=1e-12, atol=1e-15 * np.abs(expected).max())


@pytest.mark.parametrize("padding", ["odd", "even"])
def test_forward_backward_is_scipys_sosfiltfilt(padding):
    """io.sections' compiled filter gives scipy's sosfiltfilt to the last bit: low- and
    high-pass, cut-offs across the residual analysis's range, padded and not, many columns
    and one."""
    from scipy.signal import sosfiltfilt

    from shoulder_mj.io.filtering import _butterworth_sections
    from shoulder_mj.io.sections import forward_backward

    rng = np.random.default_rng(3)
    for x in (rng.normal(size=(300, 7)).cumsum(axis=0), rng.normal(size=(20, 1))):
        for kind in ("lowpass", "highpass"):
            for cutoff in np.geomspace(0.05, 45.0, 12):
                sections = _butterworth_sections(cutoff, RATE, kind)
                for padlen in (0, 5, x.shape[0] - 1):
                    expected = sosfiltfilt(sections, x, axis=0, padtype=padding, padlen=padlen)
                    assert np.array_equal(forward_backward(sections, x, padlen, padding),
                                          expected)
