"""Tests of shoulder_mj.names: the contract lists of DESIGN.md and the mapping reader."""

import pytest

from shoulder_mj.errors import InputFileError
from shoulder_mj.names import COORDINATES, EMG_MUSCLES, GLENOID_LANDMARKS, LANDMARKS, MUSCLE_GROUPS
from shoulder_mj.io.textfiles import read_name_mapping


def test_lists_have_the_sizes_the_spec_states():
    assert len(LANDMARKS) == 15 and len(GLENOID_LANDMARKS) == 6
    assert len(COORDINATES) == 11  # SPEC §1: 11 generalized coordinates
    assert len(MUSCLE_GROUPS) == 42  # SPEC §1: 42 muscle groups
    assert len(EMG_MUSCLES) == 15  # SPEC §2: 15 muscles had EMG
    for names in (LANDMARKS, GLENOID_LANDMARKS, COORDINATES, MUSCLE_GROUPS, EMG_MUSCLES):
        assert len(set(names)) == len(names)
    assert set(EMG_MUSCLES) <= set(MUSCLE_GROUPS)
    assert not set(LANDMARKS) & set(GLENOID_LANDMARKS)


def test_read_name_mapping(tmp_path):
    path = tmp_path / "map.toml"
    path.write_text('[things]\n"Lab A" = "AC"\nLabB = "AA"\n')
    assert read_name_mapping(path, "things", LANDMARKS, "landmark code") == {
        "Lab A": "AC", "LabB": "AA"}


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('[things]\nX = "ZZ"\n', "unknown landmark code 'ZZ'; known: IJ, PX"),
        ('[things]\nX = "AC"\nY = "AC"\n', "several labels ('X', 'Y')"),
        ('[other]\nX = "AC"\n', "no [things] table (found: other)"),
        ("[things]\nX = 3\n", "must map to a landmark code string"),
        ('[things]\nX = "AC\n', "line 2"),
    ],
)
def test_read_name_mapping_errors_name_the_file_and_the_problem(tmp_path, text, message):
    path = tmp_path / "map.toml"
    path.write_text(text)
    with pytest.raises(InputFileError, match="map.toml") as info:
        read_name_mapping(path, "things", LANDMARKS, "landmark code")
    assert message in str(info.value)
