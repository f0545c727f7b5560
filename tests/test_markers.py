"""Tests of shoulder_mj.io.markers: TRC/C3D reading, TRC writing, gaps, mapping, filtering."""

import ezc3d
import numpy as np
import pytest

from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.io.markers import (Gap, MarkerTrajectories, lowpass_markers, read_c3d,
                                    marker_definitions, read_marker_mapping, read_markers, read_trc,
                                    write_trc)

RATE = 100.0  # [Hz]
NAMES = ("IJ", "AC", "EM")


def _trajectories(n_frames: int = 50, seed: int = 8) -> MarkerTrajectories:
    """Smooth synthetic trajectories [m]: a different slow sine per marker and axis."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames) / RATE
    phase = rng.uniform(0, 2 * np.pi, (1, len(NAMES), 3))
    offset = rng.uniform(-0.3, 0.3, (1, len(NAMES), 3))
    positions = offset + 0.05 * np.sin(2 * np.pi * 0.7 * t[:, None, None] + phase)
    return MarkerTrajectories(NAMES, t, positions, RATE)


def _with_nan(trajectories: MarkerTrajectories, marker: int, frames: slice) -> MarkerTrajectories:
    positions = trajectories.positions.copy()
    positions[frames, marker, :] = np.nan
    return MarkerTrajectories(trajectories.names, trajectories.time, positions, trajectories.rate)


def _write_c3d(path, labels, positions_in_units, units, rate=RATE):
    """A C3D file written with ezc3d directly (independent of the reader under test)."""
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = list(labels)
    c3d.add_parameter("POINT", "UNITS", [units])  # ezc3d does not write it by itself
    n_frames, n_markers, _ = positions_in_units.shape
    points = np.ones((4, n_markers, n_frames))
    points[:3] = np.transpose(positions_in_units, (2, 1, 0))
    c3d["data"]["points"] = points
    c3d.write(str(path))


def test_trc_round_trip_is_exact(tmp_path):
    trajectories = _with_nan(_trajectories(), 1, slice(10, 13))
    write_trc(tmp_path / "a.trc", trajectories)
    back = read_trc(tmp_path / "a.trc")
    assert back.names == NAMES and back.rate == RATE
    np.testing.assert_array_equal(back.time, trajectories.time)
    np.testing.assert_array_equal(back.positions, trajectories.positions)  # NaN included


def test_trc_in_millimetres_is_read_in_metres(tmp_path):
    trajectories = _trajectories()
    write_trc(tmp_path / "mm.trc", trajectories, units="mm")
    assert "\tmm\t" in (tmp_path / "mm.trc").read_text().splitlines()[2]
    back = read_markers(tmp_path / "mm.trc")
    np.testing.assert_allclose(back.positions, trajectories.positions, rtol=1e-14, atol=1e-16)


def test_trc_written_by_another_tool_with_empty_fields(tmp_path):
    text = (
        "PathFileType\t4\t(X/Y/Z)\tlab.trc\n"
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\n"
        "50.00\t50.00\t3\t2\tmm\t50.00\n"
        "Frame#\tTime\tRSHO\t\t\tRELB\t\t\n"
        "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
        "\n"
        "1\t0.00\t100\t200\t300\t1\t2\t3\n"
        "2\t0.02\t\t\t\t4\t5\t6\n"  # RSHO missing
        "3\t0.04\t110\t210\t310\tNaN\tNaN\tNaN\t\n"  # RELB missing, trailing tab
    )
    (tmp_path / "lab.trc").write_text(text)
    trajectories = read_trc(tmp_path / "lab.trc")
    assert trajectories.names == ("RSHO", "RELB") and trajectories.rate == 50.0
    np.testing.assert_allclose(trajectories.marker("RSHO")[0], [0.1, 0.2, 0.3])
    np.testing.assert_allclose(trajectories.marker("RELB")[1], [0.004, 0.005, 0.006])
    gaps = trajectories.gaps()
    assert [(g.first_frame, g.last_frame) for g in gaps["RSHO"]] == [(1, 1)]
    assert [(g.first_frame, g.last_frame) for g in gaps["RELB"]] == [(2, 2)]


def test_trc_with_a_stale_num_frames_but_even_time_is_read_as_it_is(tmp_path):
    """An edited file (the SHRUG trials of Seth 2019: NumFrames 462, 444 rows) is read with
    its rows when the Time column is evenly stepped; a jump in it is an error naming both."""
    text = ("PathFileType\t4\t(X/Y/Z)\tlab.trc\n"
            "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
            "100\t100\t7\t1\tmm\n"
            "Frame#\tTime\tRSHO\t\t\n\t\tX1\tY1\tZ1\n\n")
    rows = "".join(f"{k}\t{k / 100:g}\t{100 + k}\t200\t300\n" for k in range(4))
    (tmp_path / "lab.trc").write_text(text + rows)
    assert read_trc(tmp_path / "lab.trc").time.size == 4
    (tmp_path / "jump.trc").write_text(text + rows + "4\t0.08\t104\t200\t300\n")
    with pytest.raises(InputFileError, match=r"NumFrames is '7' but the file has 5 frames; "
                                             r"the Time column jumps from 0.03 to 0.08 s"):
        read_trc(tmp_path / "jump.trc")


@pytest.mark.parametrize(("units", "scale"), [("mm", 1e3), ("m", 1.0)])
def test_c3d_written_by_ezc3d_is_read_in_metres(tmp_path, units, scale):
    trajectories = _trajectories()
    positions = trajectories.positions * scale
    positions[5:8, 2, :] = np.nan
    _write_c3d(tmp_path / "a.c3d", NAMES, positions, units)
    back = read_markers(tmp_path / "a.c3d")
    assert back.names == NAMES and back.rate == RATE
    np.testing.assert_allclose(back.time, trajectories.time, atol=1e-12)
    expected = positions / scale
    np.testing.assert_allclose(back.positions, expected, atol=1e-5)  # float32 in the file
    assert [(g.first_frame, g.last_frame) for g in back.gaps()["EM"]] == [(5, 7)]


def test_c3d_errors(tmp_path):
    _write_c3d(tmp_path / "a.c3d", NAMES, _trajectories().positions, "inch")
    with pytest.raises(InputFileError, match=r"a.c3d, parameter POINT:UNITS: unknown length "
                                             r"unit 'inch'; known: mm, cm, m"):
        read_c3d(tmp_path / "a.c3d")
    (tmp_path / "junk.c3d").write_bytes(b"not a c3d file at all")
    with pytest.raises(InputFileError, match="junk.c3d"):
        read_c3d(tmp_path / "junk.c3d")
    with pytest.raises(InputFileError, match="missing.c3d: no such C3D file"):
        read_c3d(tmp_path / "missing.c3d")


def test_unknown_extension_is_an_error(tmp_path):
    with pytest.raises(InputFileError, match=r"a.csv: unknown marker file type '.csv'; "
                                             r"known: .trc, .c3d"):
        read_markers(tmp_path / "a.csv")


_TRC_HEAD = ("PathFileType\t4\t(X/Y/Z)\tb.trc\nDataRate\tNumMarkers\tUnits\n100\t1\tmm\n"
             "Frame#\tTime\tAC\t\t\n\t\tX1\tY1\tZ1\n")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("hello\n", "line 1: not a TRC file"),
        (_TRC_HEAD.replace("Units", "Unit"), "line 2: header has no Units"),
        (_TRC_HEAD.replace("\tmm", "\tft"), r"line 3 \(Units\): unknown length unit 'ft'"),
        (_TRC_HEAD.replace("\t1\t", "\t2\t"), "line 4: 1 marker names but NumMarkers is 2"),
        (_TRC_HEAD + "1\t0\t1\t2\tx\n", r"line 6, column 5 \(AC z\): not a number: 'x'"),
        (_TRC_HEAD + "1\t0\t1\t2\t3\t4\n", "line 6: 6 fields, expected 5"),
        (_TRC_HEAD + "1\t0\t1\t2\t3\n2\t0\t1\t2\t3\n", "time must be finite and strictly"),
    ],
)
def test_malformed_trc_names_file_and_line(tmp_path, text, message):
    (tmp_path / "b.trc").write_text(text)
    with pytest.raises(InputFileError, match="b.trc") as info:
        read_trc(tmp_path / "b.trc")
    assert info.match(message)


def test_marker_subset_renamed_and_frames():
    trajectories = _trajectories()
    with pytest.raises(InvalidParameterError, match="unknown marker 'GH'; known: IJ, AC, EM"):
        trajectories.marker("GH")
    subset = trajectories.subset(["EM", "IJ"])
    assert subset.names == ("EM", "IJ")
    np.testing.assert_array_equal(subset.marker("IJ"), trajectories.marker("IJ"))
    renamed = trajectories.renamed({"EM": "EL", "XX": "GH"})  # XX absent: ignored
    assert renamed.names == ("IJ", "AC", "EL")
    with pytest.raises(InvalidParameterError, match="duplicate marker names: AC"):
        trajectories.renamed({"IJ": "AC"})
    part = trajectories.frames(10, 20)
    np.testing.assert_array_equal(part.time, trajectories.time[10:20])
    with pytest.raises(InvalidParameterError, match="frames 10:60 outside 0:50"):
        trajectories.frames(10, 60)


def test_trajectories_validate_and_copy_their_inputs():
    trajectories = _trajectories()
    positions = trajectories.positions.copy()
    copy = MarkerTrajectories(NAMES, trajectories.time, positions, RATE)
    positions[:] = 0.0
    assert np.all(copy.positions != 0.0)
    with pytest.raises(ValueError):
        copy.positions[0, 0, 0] = 1.0  # read-only
    with pytest.raises(InvalidParameterError, match="do not match 2 markers"):
        MarkerTrajectories(NAMES[:2], trajectories.time, trajectories.positions, RATE)
    with pytest.raises(InvalidParameterError, match="duplicate marker names: AC"):
        MarkerTrajectories(("AC", "AC", "EM"), trajectories.time, trajectories.positions, RATE)


def test_gaps_report_frame_ranges():
    trajectories = _with_nan(_with_nan(_trajectories(), 0, slice(3, 5)), 0, slice(20, 21))
    gaps = trajectories.gaps()
    assert set(gaps) == set(NAMES) and gaps["AC"] == () and gaps["EM"] == ()
    assert gaps["IJ"] == (Gap(3, 4), Gap(20, 20))
    assert [g.n_frames for g in gaps["IJ"]] == [2, 1]


def test_fill_gaps_with_a_cubic_spline():
    truth = _trajectories()
    gappy = _with_nan(_with_nan(truth, 0, slice(10, 15)), 2, slice(30, 32))
    filled = gappy.fill_gaps(max_gap_frames=5)
    assert all(g == () for g in filled.gaps().values())
    # 0.7 Hz sine at 100 Hz: a cubic spline through the neighbours is within a micrometre.
    np.testing.assert_allclose(filled.positions, truth.positions, atol=1e-6)
    np.testing.assert_array_equal(filled.marker("AC"), truth.marker("AC"))
    assert np.isnan(gappy.positions).any()  # the original is unchanged


def test_fill_gaps_errors_name_marker_and_frames():
    gappy = _with_nan(_with_nan(_trajectories(), 0, slice(10, 16)), 2, slice(0, 2))
    with pytest.raises(InvalidParameterError) as info:
        gappy.fill_gaps(max_gap_frames=5)
    assert "IJ frames 10-15 (6 frames)" in str(info.value)
    assert "EM frames 0-1 (at the start)" in str(info.value)
    with pytest.raises(InvalidParameterError, match="max_gap_frames must be an integer"):
        gappy.fill_gaps(max_gap_frames=2.5)


def test_marker_mapping_renames_lab_labels(tmp_path):
    (tmp_path / "map.toml").write_text('[markers]\n"Sub:LACR" = "AC"\nSTRN = "IJ"\n')
    mapping = read_marker_mapping(tmp_path / "map.toml")
    assert mapping.labels == {"Sub:LACR": "AC", "STRN": "IJ"} and mapping.combinations == {}
    lab = _trajectories().renamed({"IJ": "STRN", "AC": "Sub:LACR"})
    write_trc(tmp_path / "lab.trc", lab)
    trajectories = read_markers(tmp_path / "lab.trc", mapping)
    assert trajectories.names == NAMES


def test_marker_mapping_defines_weighted_landmark_combinations(tmp_path):
    (tmp_path / "map.toml").write_text('[markers]\nSTRN = "IJ"\n'
                                       'centijc7 = { IJ = 0.5, C7 = 0.5 }\n'
                                       'centelbow = { EM = 0.5, EL = 0.5 }\n')
    mapping = read_marker_mapping(tmp_path / "map.toml")
    assert mapping.combinations == {"centijc7": {"IJ": 0.5, "C7": 0.5},
                                    "centelbow": {"EM": 0.5, "EL": 0.5}}
    definitions = marker_definitions(("IJ", "centijc7", "other", "centelbow"), mapping)
    assert definitions == {"IJ": {"IJ": 1.0}, "centijc7": {"IJ": 0.5, "C7": 0.5},
                           "centelbow": {"EM": 0.5, "EL": 0.5}}


@pytest.mark.parametrize("line, message", [
    ("a = { IJ = 0.5, C7 = 0.4 }", "weights sum to 0.9; they must sum to 1"),
    ("a = { IJ = 0.5, XX = 0.5 }", "unknown landmark code 'XX'"),
    ("a = { IJ = 'half', C7 = 0.5 }", "weight of IJ must be a number"),
    ("IJ = { IJ = 0.5, C7 = 0.5 }", "a combination needs a label of its own"),
    ("a = 3", "must be a landmark code or a table of landmark weights"),
])
def test_bad_marker_combinations_are_named(tmp_path, line, message):
    (tmp_path / "map.toml").write_text(f"[markers]\n{line}\n")
    with pytest.raises(InputFileError, match=r"map.toml: \[markers\] '(a|IJ)'.*" + message):
        read_marker_mapping(tmp_path / "map.toml")


def test_marker_mapping_with_unknown_code(tmp_path):
    (tmp_path / "map.toml").write_text('[markers]\nLACR = "ACR"\n')
    with pytest.raises(InputFileError, match=r"map.toml: \[markers\] 'LACR' maps to unknown "
                                             r"landmark code 'ACR'; known: IJ, PX, C7"):
        read_marker_mapping(tmp_path / "map.toml")


def test_mapping_that_makes_duplicates_names_the_file(tmp_path):
    write_trc(tmp_path / "a.trc", _trajectories())
    with pytest.raises(InputFileError, match="a.trc: after renaming.*duplicate marker names: AC"):
        read_markers(tmp_path / "a.trc", {"IJ": "AC"})


def test_lowpass_markers_reduces_noise_and_reports_cutoffs():
    rng = np.random.default_rng(9)
    truth = _trajectories(n_frames=600)
    noisy = MarkerTrajectories(NAMES, truth.time,
                               truth.positions + rng.normal(0, 1e-3, truth.positions.shape), RATE)
    result = lowpass_markers(noisy)
    assert result.cutoffs.shape == (3, 3)
    assert np.all((result.cutoffs > 0.7) & (result.cutoffs < 10.0))
    error = np.sqrt(np.mean((result.trajectories.positions - truth.positions) ** 2))
    assert error < 0.5e-3
    fixed = lowpass_markers(noisy, cutoff=6.0)
    assert np.all(fixed.cutoffs == 6.0)
    with pytest.raises(InvalidParameterError, match="AC x: 3 NaN.*first at index 4"):
        lowpass_markers(_with_nan(noisy, 1, slice(4, 7)))
