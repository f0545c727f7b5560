"""Tests of shoulder_mj.io.emg: EMG readers and processing to excitations (SPEC §4)."""

from pathlib import Path

import ezc3d
import numpy as np
import pytest

from shoulder_mj.io.emg import (EmgRecording, NoraxonLayout, envelope, process_emg,
                                process_emg_files, read_channel_mapping, read_emg)
from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.io.storage import Storage, read_storage, write_storage

RATE = 1500.0  # [Hz], as in the thesis (6.2.2)
MAPPING = {"EMG 1": "deltoid_acromial", "EMG 2": "deltoid_clavicular"}
EXPECTED_RECTIFIED_MEAN = np.sqrt(2 / np.pi)  # E|x| for x ~ N(0, 1)
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SETH_CHANNELS = ("AD", "MD", "PD", "TS", "TM", "TI", "Infra", "SA", "LatD", "PM_Sternal",
                 "PM_Clav", "TMajor", "Bic", "Tric")
NORAXON_HEADER = ("\t// User name\n29-11-2018\t// Evaluation date\n"
                  "AABD02\t13-1-2010\t18:29:36:062\t// Source file name and timestamp\n"
                  "{rate}\t// Measurement rate\n8.460\t// Data capture period\n"
                  "BUTTERWORTH FILTER\t// Smoothing function\n"
                  "SET BAD DATA TO ZERO\t// Data repair function\n\n")


def _modulation(t: np.ndarray) -> np.ndarray:
    """Slow activation pattern in [0.2, 1]: a 0.5 Hz raised cosine."""
    return 0.2 + 0.8 * np.sin(np.pi * 0.5 * t) ** 2


def _signs(rng, n: int) -> np.ndarray:
    """Random-sign white noise: its rectified value is 1, so an envelope of a * noise is close
    to a, with far smaller fluctuations than Gaussian noise (tighter tests of normalisation)."""
    return rng.choice([-1.0, 1.0], n)


def _recording(rng, amplitudes, duration=4.0, source="trial", start=0.0) -> EmgRecording:
    """Amplitude-modulated random-sign noise, one channel per amplitude a (channel k+1 is
    'EMG k+1', envelope close to a * modulation), plus an unmapped channel."""
    t = start + np.arange(int(duration * RATE)) / RATE
    data = np.column_stack([a * _modulation(t) * _signs(rng, t.size) for a in amplitudes]
                           + [rng.normal(size=t.size)])
    channels = tuple(f"EMG {k + 1}" for k in range(len(amplitudes))) + ("trigger",)
    return EmgRecording(channels, t, data, RATE, source)


def _mvc(rng, amplitudes, source="mvc") -> EmgRecording:
    """Constant-amplitude random-sign noise: its envelope maximum is close to a."""
    t = np.arange(int(3 * RATE)) / RATE
    data = np.column_stack([a * _signs(rng, t.size) for a in amplitudes]
                           + [rng.normal(size=t.size)])
    channels = tuple(f"EMG {k + 1}" for k in range(len(amplitudes))) + ("trigger",)
    return EmgRecording(channels, t, data, RATE, source)


@pytest.mark.parametrize("lowpass_hz", [5.0, None])
def test_envelope_of_gaussian_noise_tracks_the_modulation(lowpass_hz):
    rng = np.random.default_rng(10)
    t = np.arange(int(6 * RATE)) / RATE
    raw = 2.0 * _modulation(t) * rng.normal(size=t.size)
    result = envelope(raw, RATE, 30.0, lowpass_hz)
    expected = 2.0 * EXPECTED_RECTIFIED_MEAN * _modulation(t)
    ratio = result.data / expected
    assert np.corrcoef(result.data, expected)[0, 1] > 0.97  # edges included
    assert np.median(np.abs(ratio - 1)) < 0.06  # the high-pass removes 30/750 of the power
    assert np.all(np.abs(ratio - 1) < 0.3)
    if lowpass_hz is None:  # residual analysis: above the 1 Hz content, an envelope cut-off
        assert 0.5 < result.cutoffs[0] < 10.0


def test_mvc_normalisation_mean_and_std_over_trials():
    rng = np.random.default_rng(11)
    mvc = _mvc(rng, [1.0, 2.0])
    trials = [_recording(rng, [scale, 2.0 * scale], source=f"trial {k}")
              for k, scale in enumerate((0.3, 0.5, 0.7))]
    excitations = process_emg(trials, mvc, MAPPING, lowpass_hz=4.0)
    assert excitations.groups == ("deltoid_clavicular", "deltoid_acromial")  # MUSCLE_GROUPS order
    assert excitations.n_trials == 3 and excitations.lowpass_hz == (4.0, 4.0)
    assert excitations.mean.max() <= 1.0 and excitations.mean.min() >= 0.0
    t = excitations.time
    np.testing.assert_array_equal(t, trials[0].time)
    middle = (t > 0.5) & (t < 3.5)
    # Trial envelope / MVC envelope maximum = scale * modulation, up to the noise in both.
    for j in range(2):
        np.testing.assert_allclose(excitations.mean[middle, j], 0.5 * _modulation(t[middle]),
                                   rtol=0.12)
        np.testing.assert_allclose(excitations.std[middle, j], 0.2 * _modulation(t[middle]),
                                   rtol=0.2)  # a difference of noisy envelopes: noisier
    assert max(excitations.peak_before_clipping) < 1.0


def test_trials_above_the_mvc_are_clipped_and_reported():
    rng = np.random.default_rng(12)
    excitations = process_emg([_recording(rng, [3.0, 0.5])], _mvc(rng, [1.0, 1.0]), MAPPING,
                              lowpass_hz=4.0)
    assert excitations.mean.max() == 1.0
    assert excitations.peak_before_clipping[1] > 2.0  # EMG 1 = deltoid_acromial, 3x the MVC
    assert np.all(excitations.std == 0.0)  # one trial


def test_resampling_onto_a_motion_time_base():
    rng = np.random.default_rng(13)
    trials = [_recording(rng, [0.5, 0.5]), _recording(rng, [0.5, 0.5], start=0.1)]
    motion_time = np.arange(0.2, 3.0, 0.01)  # 100 Hz
    excitations = process_emg(trials, _mvc(rng, [1.0, 1.0]), MAPPING, motion_time, lowpass_hz=4.0)
    assert excitations.mean.shape == (motion_time.size, 2)
    np.testing.assert_array_equal(excitations.time, motion_time)
    np.testing.assert_allclose(excitations.mean[:, 0], 0.5 * _modulation(motion_time), rtol=0.12)
    common = process_emg(trials, _mvc(rng, [1.0, 1.0]), MAPPING, lowpass_hz=4.0).time
    assert common[0] >= 0.1 and common[-1] <= trials[0].time[-1]  # the common range
    with pytest.raises(InvalidParameterError, match=r"time_base 0.05-3.99 s lies outside the "
                                                    r"EMG recording trial \(0.1-4.09933 s\)"):
        process_emg(trials, _mvc(rng, [1.0, 1.0]), MAPPING, np.arange(0.05, 4.0, 0.01),
                    lowpass_hz=4.0)


def test_residual_cutoffs_are_shared_by_trials_and_mvc():
    rng = np.random.default_rng(14)
    trials = [_recording(rng, [1.0, 1.0], duration=3.0) for _ in range(2)]
    excitations = process_emg(trials, _mvc(rng, [1.0, 1.0]), MAPPING)
    assert all(0.5 < c < 10.0 for c in excitations.lowpass_hz)


def test_processing_errors_name_file_and_channel():
    rng = np.random.default_rng(15)
    trial = _recording(rng, [1.0, 1.0], source="t1.c3d")
    mvc = _mvc(rng, [1.0, 1.0])
    with pytest.raises(InputFileError, match=r"t1.c3d: no EMG of biceps_long \(channel 'EMG 7' "
                                             r"of the mapping\); channels: EMG 1, EMG 2, trigger"):
        process_emg([trial], mvc, {"EMG 7": "biceps_long"})
    for offset in (0.0, 0.7):  # flat, and a constant offset only (removed by the high-pass)
        flat = EmgRecording(mvc.channels, mvc.time, mvc.data * [1.0, 0.0, 1.0] + offset, RATE,
                            "mvc.csv")
        with pytest.raises(InputFileError, match=r"mvc.csv: MVC of \w+ \(channel 'EMG 2'\) has no "
                                                "envelope"):
            process_emg([trial], flat, MAPPING, lowpass_hz=4.0)
    with pytest.raises(InvalidParameterError, match="'EMG 1' maps to unknown muscle group "
                                                    "'deltoid_mid'; known: subclavius"):
        process_emg([trial], mvc, {"EMG 1": "deltoid_mid"})
    data = trial.data.copy()
    data[100, 0] = np.nan
    gappy = EmgRecording(trial.channels, trial.time, data, RATE, "t2.csv")
    with pytest.raises(InputFileError, match=r"t2.csv, sample 100 \(t = 0.06667 s\), channel "
                                             "'EMG 1': 1 NaN/inf sample"):
        process_emg([gappy], mvc, MAPPING, lowpass_hz=4.0)
    with pytest.raises(InvalidParameterError, match="'EMG 1' and 'EMG 2' both map to 'brachialis'"):
        process_emg([trial], mvc, {"EMG 1": "brachialis", "EMG 2": "brachialis"})
    with pytest.raises(InvalidParameterError, match="no EMG trials"):
        process_emg([], mvc, MAPPING)


def _write_c3d_analogs(path, recording: EmgRecording) -> None:
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [100.0]
    c3d["parameters"]["ANALOG"]["RATE"]["value"] = [recording.rate]
    c3d["parameters"]["ANALOG"]["LABELS"]["value"] = list(recording.channels)
    c3d["parameters"]["POINT"]["LABELS"]["value"] = ["AC"]  # ezc3d needs point frames
    c3d["data"]["points"] = np.ones((4, 1, int(recording.time.size * 100.0 / recording.rate)))
    c3d["data"]["analogs"] = recording.data.T[None, :, :]
    c3d.write(str(path))


def _write_csv(path, recording: EmgRecording) -> None:
    rows = [",".join(["time", *(f'"{c}"' for c in recording.channels)])]
    rows += [",".join(map(repr, [t, *row]))
             for t, row in zip(recording.time.tolist(), recording.data.tolist(), strict=True)]
    path.write_text("\n".join(rows) + "\n")


def _write_sto(path, recording: EmgRecording) -> None:
    data = np.column_stack([recording.time, recording.data])
    write_storage(path, Storage(("time", *recording.channels), data, False, "emg"))


@pytest.mark.parametrize(("suffix", "writer", "atol"), [
    (".c3d", _write_c3d_analogs, 1e-6), (".csv", _write_csv, 0.0), (".sto", _write_sto, 0.0)])
def test_readers_give_back_what_was_written(tmp_path, suffix, writer, atol):
    recording = _recording(np.random.default_rng(16), [1e-3, 2e-3], duration=0.2)
    path = tmp_path / f"trial{suffix}"
    writer(path, recording)
    back = read_emg(path)
    assert back.channels == recording.channels and back.source == str(path)
    assert back.rate == pytest.approx(RATE, rel=1e-9)
    np.testing.assert_allclose(back.time, recording.time, atol=1e-12)
    np.testing.assert_allclose(back.data, recording.data, atol=atol, rtol=1e-6)  # c3d: float32


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("t,EMG 1\n0,1\n", r"line 1, column 1: expected 'time', got 't'"),
        ("time,EMG 1\n0,1\n0.001,x\n", r"line 3, column 2 \(EMG 1\): not a number: 'x'"),
        ("time,EMG 1\n0,1\n0.001\n", "line 3: 1 fields, expected 2"),
        ("time,EMG 1\n0,1\n0.001,1\n0.0025,1\n0.003,1\n", r"not uniformly sampled \(sample 2"),
        ("time,EMG 1\n0,1\n", "time must increase over at least 2 samples"),
    ],
)
def test_malformed_csv_names_file_and_line(tmp_path, text, message):
    (tmp_path / "e.csv").write_text(text)
    with pytest.raises(InputFileError, match="e.csv") as info:
        read_emg(tmp_path / "e.csv")
    assert info.match(message)


def test_unknown_emg_file_type(tmp_path):
    with pytest.raises(InputFileError, match=r"e.txt: unknown EMG file type '.txt'"):
        read_emg(tmp_path / "e.txt")


def test_channel_mapping_validates_group_names(tmp_path):
    (tmp_path / "map.toml").write_text('[channels]\n"EMG 1" = "deltoid_acromial"\n'
                                       'SA = ["serratus_anterior_middle", '
                                       '"serratus_anterior_lower"]\n')
    mapping = read_channel_mapping(tmp_path / "map.toml")
    assert mapping.groups == {"EMG 1": ("deltoid_acromial",),
                              "SA": ("serratus_anterior_middle", "serratus_anterior_lower")}
    assert mapping.headerless is None
    (tmp_path / "bad.toml").write_text('[channels]\n"EMG 1" = "deltoid_mid"\n')
    with pytest.raises(InputFileError, match=r"bad.toml: \[channels\] 'EMG 1' maps to unknown "
                                             r"muscle group 'deltoid_mid'; known: subclavius"):
        read_channel_mapping(tmp_path / "bad.toml")
    (tmp_path / "twice.toml").write_text('[channels]\nA = "teres_major"\nB = ["teres_major"]\n')
    with pytest.raises(InputFileError, match="maps 'teres_major' twice \\(channels 'A' and 'B'"):
        read_channel_mapping(tmp_path / "twice.toml")
    (tmp_path / "layout.toml").write_text('[channels]\nA = "teres_major"\n'
                                          '[headerless]\nchannels = ["A"]\nrate_hz = -1\n')
    with pytest.raises(InputFileError, match=r"layout.toml: \[headerless\] must hold"):
        read_channel_mapping(tmp_path / "layout.toml")


def test_the_example_channel_map_names_the_14_channels_of_the_data_set():
    mapping = read_channel_mapping(EXAMPLES / "emg_maps" / "seth2019_noraxon.toml")
    assert tuple(mapping.groups) == SETH_CHANNELS
    assert mapping.headerless == NoraxonLayout(SETH_CHANNELS, 1000.0)


def test_process_emg_files_writes_excitations(tmp_path):
    rng = np.random.default_rng(17)
    raw_paths = []
    for k in range(2):
        raw_paths.append(tmp_path / f"trial{k}.csv")
        _write_csv(raw_paths[-1], _recording(rng, [0.4, 0.6], duration=2.0))
    _write_sto(tmp_path / "mvc.sto", _mvc(rng, [1.0, 1.0]))
    (tmp_path / "map.toml").write_text(
        '[channels]\n"EMG 1" = "deltoid_acromial"\n"EMG 2" = "deltoid_clavicular"\n')
    out = tmp_path / "excitations.sto"
    motion_time = np.arange(0.0, 1.9, 0.01)
    storage = process_emg_files(raw_paths, tmp_path / "mvc.sto", tmp_path / "map.toml", out,
                                time_base=motion_time, lowpass_hz=4.0)
    written = read_storage(out)
    assert written.columns == ("time", "deltoid_clavicular", "deltoid_acromial",
                               "deltoid_clavicular_std", "deltoid_acromial_std")
    np.testing.assert_array_equal(written.data, storage.data)
    np.testing.assert_array_equal(written.time, motion_time)
    assert written.name == "excitations" and not written.in_degrees
    assert written.metadata["n_trials"] == "2" and written.metadata["highpass_hz"] == "30.0"
    assert written.metadata["lowpass_hz.deltoid_acromial"] == "4.0"
    means = written.data[:, 1:3]
    assert means.min() >= 0.0 and means.max() <= 1.0
    np.testing.assert_allclose(written.column("deltoid_acromial"), 0.4 * _modulation(motion_time),
                               rtol=0.12)


def _write_noraxon(path, recording: EmgRecording, header: bool = True) -> None:
    """A Noraxon text export of `recording` (frame number first, trailing tab), with or
    without its header lines."""
    rows = "".join(f"{k}\t" + "".join(f"{v:.6f}\t" for v in row) + "\n"
                   for k, row in enumerate(recording.data))
    names = "Frame #\t" + "".join(f"{c}\t" for c in recording.channels) + "\n"
    path.write_text((NORAXON_HEADER.format(rate=f"{recording.rate:.3f}") + names
                     if header else "") + rows)


def test_noraxon_export_with_and_without_header(tmp_path):
    recording = _recording(np.random.default_rng(21), [0.5, 0.8], duration=0.2)
    _write_noraxon(tmp_path / "a.exp", recording)
    back = read_emg(tmp_path / "a.exp")
    assert back.channels == recording.channels and back.rate == RATE
    np.testing.assert_allclose(back.data, recording.data, atol=5e-7)
    np.testing.assert_allclose(back.time, np.arange(recording.time.size) / RATE)
    assert back.first_line == 10 and back.where(3).endswith("a.exp, line 13 (t = 0.002 s)")
    _write_noraxon(tmp_path / "b.exp", recording, header=False)
    with pytest.raises(InputFileError, match=r"b.exp, line 1: numbers without a Noraxon header"):
        read_emg(tmp_path / "b.exp")
    layout = NoraxonLayout(recording.channels, RATE)
    headerless = read_emg(tmp_path / "b.exp", layout)
    np.testing.assert_array_equal(headerless.data, back.data)
    assert headerless.first_line == 1
    with pytest.raises(InputFileError, match=r"b.exp, line 1: expected the frame number and 4 "):
        read_emg(tmp_path / "b.exp", NoraxonLayout(("x", *recording.channels), RATE))


@pytest.mark.parametrize(("edit", "message"), [
    (lambda t: t.replace("Frame #", "Frames"), "a.exp: no 'Frame #' row of channel names"),
    (lambda t: t.replace("// Measurement rate", "// rate"), "no '// Measurement rate' line"),
    (lambda t: t.replace("1500.000\t", "fast\t"), "a.exp, line 4: measurement rate 'fast'"),
    (lambda t: t.replace("\n7\t", "\n8\t"), "a.exp, line 17: frame 8 follows frame 6"),
    (lambda t: t.replace("\n5\t", "\n5\tx"), "a.exp, line 15: expected the frame number"),
])
def test_noraxon_errors_name_file_and_line(tmp_path, edit, message):
    _write_noraxon(tmp_path / "a.exp", _recording(np.random.default_rng(22), [0.5], 0.1))
    (tmp_path / "a.exp").write_text(edit((tmp_path / "a.exp").read_text()))
    with pytest.raises(InputFileError, match=message):
        read_emg(tmp_path / "a.exp")


def test_normalisation_without_mvc_by_the_peak_over_the_trials():
    rng = np.random.default_rng(23)
    trials = [_recording(rng, [scale, 2.0 * scale], source=f"trial{k}.exp")
              for k, scale in enumerate((0.3, 0.6))]
    louder = _recording(rng, [1.2, 2.4], source="louder.exp")
    alone = process_emg(trials[:1], None, MAPPING, lowpass_hz=4.0, peak_over=[louder, trials[1]])
    assert alone.normalisation == "peak envelope over 3 trials: trial0.exp, louder.exp, trial1.exp"
    assert alone.to_storage().metadata["units"].startswith("fraction of the channel's peak")
    # the envelope peaks near the modulation's maximum 1: trial 0 reaches 0.3 / 1.2 of the peak
    np.testing.assert_allclose(alone.mean.max(axis=0), 0.25, rtol=0.08)
    both = process_emg(trials, None, MAPPING, lowpass_hz=4.0, peak_over=trials)
    assert both.normalisation.startswith("peak envelope over 2 trials")
    np.testing.assert_allclose(max(both.peak_before_clipping), 1.0)
    one_channel = _recording(rng, [1.2], source="one_channel.exp")
    with pytest.raises(InputFileError, match=r"one_channel.exp: no EMG of deltoid_clavicular "
                                             r"\(channel 'EMG 2' of the mapping\)"):
        process_emg(trials, None, MAPPING, lowpass_hz=4.0, peak_over=[one_channel])


def test_one_electrode_for_several_groups():
    rng = np.random.default_rng(24)
    trial = _recording(rng, [0.5, 0.8])
    mapping = {"EMG 1": ("triceps_long", "triceps_lateral"), "EMG 2": "biceps_long"}
    excitations = process_emg([trial], _mvc(rng, [1.0, 1.0]), mapping, lowpass_hz=4.0)
    assert excitations.groups == ("triceps_long", "triceps_lateral", "biceps_long")
    np.testing.assert_array_equal(excitations.mean[:, 0], excitations.mean[:, 1])


def test_a_trial_shorter_than_the_filter_is_refused():
    rng = np.random.default_rng(25)
    short = _recording(rng, [0.5, 0.8], duration=0.1, source="short.exp")  # 150 samples
    with pytest.raises(InputFileError, match=r"short.exp: 150 samples \(0.1 s\) is shorter than "
                                             r"one period of the 4 Hz filter \(375 samples\)"):
        process_emg([short], _mvc(rng, [1.0, 1.0]), MAPPING, lowpass_hz=4.0)
