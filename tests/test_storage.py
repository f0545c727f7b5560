"""Tests of shoulder_mj.io.storage: OpenSim .mot/.sto reading and writing."""

import numpy as np
import pytest

from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.io.storage import Storage, in_radians, read_storage, write_storage


def _storage(rng: np.random.Generator) -> Storage:
    data = rng.normal(size=(7, 3)) * np.array([1.0, 1e-9, 1e12])
    data[:, 0] = np.arange(7) * 0.01
    data[3, 2] = np.nan
    return Storage(("time", "sc_elevation", "gh_tx"), data, True, "Coordinates",
                   {"DataType": "double", "note": "a b c"})


def test_round_trip_is_exact(tmp_path):
    storage = _storage(np.random.default_rng(1))
    write_storage(tmp_path / "a.sto", storage)
    back = read_storage(tmp_path / "a.sto")
    assert back.columns == storage.columns
    assert back.in_degrees and back.name == "Coordinates"
    assert back.metadata == {"DataType": "double", "note": "a b c"}
    np.testing.assert_array_equal(back.data, storage.data)  # bit for bit, NaN included


def test_written_header_is_opensim_version_1(tmp_path):
    storage = _storage(np.random.default_rng(2))
    write_storage(tmp_path / "a.mot", storage)
    lines = (tmp_path / "a.mot").read_text().splitlines()
    assert lines[:5] == ["Coordinates", "version=1", "nRows=7", "nColumns=3", "inDegrees=yes"]
    assert lines[7:9] == ["endheader", "time\tsc_elevation\tgh_tx"]


def test_reads_a_file_written_by_opensim_4(tmp_path):
    # STOFileAdapter layout: no name line, version=3, extra key=value lines, free text.
    text = ("DataRate=100.000000\nDataType=double\nversion=3\nOpenSimVersion=4.5-2024\n"
            "inDegrees=no\n\nUnits are S.I. units (second, meters, Newtons, ...)\n"
            "endheader\ntime\tr_shoulder_elev\tEMG 3\n0\t0.1\t1e-3\n0.01\t0.2\t-2E-3\n")
    (tmp_path / "ik.sto").write_text(text)
    storage = read_storage(tmp_path / "ik.sto")
    assert storage.name == "ik"  # no name line: the file stem
    assert storage.columns == ("time", "r_shoulder_elev", "EMG 3")
    assert not storage.in_degrees
    assert storage.metadata == {"DataRate": "100.000000", "DataType": "double",
                                "OpenSimVersion": "4.5-2024"}
    np.testing.assert_array_equal(storage.time, [0.0, 0.01])
    np.testing.assert_array_equal(storage.column("EMG 3"), [1e-3, -2e-3])


def test_reads_a_classic_mot_and_converts_angles(tmp_path):
    text = ("motion\nversion = 1\nnRows = 2\nnColumns = 3\ninDegrees = yes\nendheader\n"
            "time   gh_elevation   gh_tx\n0 90 0.5\n1 180 0.25\n\n")
    (tmp_path / "m.mot").write_text(text)
    storage = read_storage(tmp_path / "m.mot")
    assert storage.in_degrees and storage.name == "motion"
    radians = in_radians(storage, ["gh_elevation"])
    assert not radians.in_degrees
    np.testing.assert_allclose(radians.column("gh_elevation"), [np.pi / 2, np.pi])
    np.testing.assert_array_equal(radians.column("gh_tx"), [0.5, 0.25])  # not an angle
    assert in_radians(radians, ["gh_elevation"]) is radians  # already in radians
    np.testing.assert_array_equal(storage.column("gh_elevation"), [90, 180])  # not modified


def test_unknown_column_lists_the_known_ones():
    storage = _storage(np.random.default_rng(3))
    with pytest.raises(InvalidParameterError, match="unknown column 'gh_ty'; known: time, "
                                                    "sc_elevation, gh_tx"):
        storage.column("gh_ty")
    with pytest.raises(InvalidParameterError, match="unknown column 'q'"):
        in_radians(storage, ["q"])


_HEADER = "s\nversion=1\nnRows=2\nnColumns=2\ninDegrees=no\nendheader\ntime\tq\n"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("s\nversion=1\ntime\tq\n0\t1\n", "no 'endheader' line"),
        (_HEADER + "0\t1\n", "line 3: header says nRows=2 but the file has 1"),
        (_HEADER.replace("nColumns=2", "nColumns=3") + "0\t1\n1\t2\n",
         "line 4: header says nColumns=3 but the file has 2"),
        (_HEADER + "0\t1\n1\tx\n", r"line 9, column 2 \(q\): not a number: 'x'"),
        (_HEADER + "0\t1\n1\n", "line 9: 1 values, expected 2"),
        (_HEADER.replace("inDegrees=no", "inDegrees=maybe"), "line 5: inDegrees must be yes"),
        (_HEADER.replace("nRows=2", "nRows=two"), "line 3: nRows must be an integer"),
        ("s\nendheader\n", "line 3: expected the column labels"),
        ("s\nendheader\ntime\ttime\n", "duplicate column labels: time"),
    ],
)
def test_malformed_files_name_the_file_and_line(tmp_path, text, message):
    (tmp_path / "bad.sto").write_text(text)
    with pytest.raises(InputFileError, match="bad.sto") as info:
        read_storage(tmp_path / "bad.sto")
    assert info.match(message)


def test_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputFileError, match="nothing.sto"):
        read_storage(tmp_path / "nothing.sto")


def test_storage_validates_and_copies_its_inputs():
    data = np.zeros((2, 2))
    storage = Storage(("time", "q"), data, False, "s")
    data[0, 0] = 5.0
    assert storage.data[0, 0] == 0.0  # copied
    with pytest.raises(ValueError):
        storage.data[0, 0] = 1.0  # read-only
    with pytest.raises(InvalidParameterError, match="does not match 3 columns"):
        Storage(("time", "q", "r"), data, False, "s")
    with pytest.raises(InvalidParameterError, match="reserved keys"):
        Storage(("time", "q"), data, False, "s", {"nRows": "2"})
    with pytest.raises(InvalidParameterError, match="storage name"):
        Storage(("time", "q"), data, False, "")
