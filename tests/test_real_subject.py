"""The real-subject chain on one second of a real trial (tests/data/seth2019_excerpt, Seth et al.
2019, CC BY 4.0; its README): the marker set of examples/marker_sets/seth2019.toml reads it."""

from pathlib import Path

import numpy as np

from shoulder_mj.io.markers import (marker_definitions, read_marker_mapping, read_markers,
                                    resolved_landmarks)
from shoulder_mj.kinematics.motion_capture import read_weights

ROOT = Path(__file__).resolve().parents[1]
EXCERPT = ROOT / "tests" / "data" / "seth2019_excerpt"
TRC = EXCERPT / "ABD02_excerpt.trc"
EMG = EXCERPT / "abd02_excerpt.exp"
MARKER_SET = ROOT / "examples" / "marker_sets" / "seth2019.toml"


def test_marker_set_reads_the_excerpt():
    mapping = read_marker_mapping(MARKER_SET)
    markers = read_markers(TRC, mapping)
    assert markers.time.size == 100 and markers.rate == 100.0 and markers.units == "mm"
    definitions = marker_definitions(markers.names, mapping)
    assert set(definitions) == set(markers.names)  # every label of the trial is used
    landmarks = resolved_landmarks(markers, definitions)
    assert set(landmarks) == {"IJ", "C7", "AA", "TS", "AI", "GH", "EM", "EL"}
    # the data set's thorax frame: IJ at the origin, C7 = 2 centijc7 - IJ behind and above it
    np.testing.assert_allclose(landmarks["IJ"], 0.0, atol=1e-12)
    assert 0.09 < np.linalg.norm(landmarks["C7"][0]) < 0.14
    weights = read_weights(MARKER_SET, (*definitions, "AA", "TS", "AI"))
    assert weights == {"AA": 0.5, "TS": 0.5, "AI": 0.5}


def test_excerpt_emg_covers_the_marker_second():
    lines = EMG.read_text().splitlines()
    assert lines[8].split("\t")[0] == "Frame #"
    channels = [c for c in lines[8].split("\t")[1:] if c.strip()]
    assert len(channels) == 14
    rows = [line for line in lines[9:] if line.strip()]
    assert len(rows) == 10 * read_markers(TRC).time.size  # 1000 Hz beside 100 Hz
    assert float(lines[3].split("\t")[0]) == 1000.0
