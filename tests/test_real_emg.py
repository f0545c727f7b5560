"""The real EMG excerpt (tests/data/seth2019, 1 s of trial ABD02 of Seth et al. 2019, CC BY 4.0)
through `emg process` without MVC and into `analyze --method eals` (issue 24)."""

import json
from pathlib import Path

import numpy as np

from shoulder_mj.cli.main import main
from shoulder_mj.io.emg import read_channel_mapping, read_emg
from shoulder_mj.io.storage import read_storage

ROOT = Path(__file__).resolve().parents[1]
EXCERPT = ROOT / "tests" / "data" / "seth2019" / "abd02_3s_to_4s.exp"
CHANNEL_MAP = ROOT / "examples" / "emg_maps" / "seth2019_noraxon.toml"


def test_the_noraxon_excerpt_reads_with_and_without_its_header(tmp_path):
    recording = read_emg(EXCERPT)
    mapping = read_channel_mapping(CHANNEL_MAP)
    assert recording.channels == tuple(mapping.groups) and recording.rate == 1000.0
    assert recording.data.shape == (1000, 14) and recording.time[-1] == 0.999
    assert np.all(np.isfinite(recording.data)) and np.ptp(recording.data, axis=0).min() > 0
    numbers_only = tmp_path / "abd02_numbers.exp"
    numbers_only.write_text("\n".join(EXCERPT.read_text().splitlines()[9:]) + "\n")
    again = read_emg(numbers_only, mapping.headerless)
    np.testing.assert_array_equal(again.data, recording.data)
    np.testing.assert_array_equal(again.time, recording.time)


def test_emg_process_without_mvc_then_eals_on_the_excerpt(tmp_path, capsys):
    excitations = tmp_path / "excitations.sto"
    assert main(["emg", "process", str(EXCERPT), "--peak-over", str(EXCERPT), "--map",
                 str(CHANNEL_MAP), "--lowpass-hz", "6", "--out", str(excitations)]) == 0
    assert "normalised by the peak envelope over 1 trials: abd02_3s_to_4s.exp" in \
        capsys.readouterr().out
    storage = read_storage(excitations)
    assert storage.metadata["normalisation"].startswith("peak envelope over 1 trials")
    groups = [g for groups in read_channel_mapping(CHANNEL_MAP).groups.values() for g in groups]
    assert sorted(storage.columns[1:]) == sorted(groups)
    values = storage.data[:, 1:]
    assert values.min() >= 0.0 and np.allclose(values.max(axis=0), 1.0)  # its own peak
    np.testing.assert_array_equal(storage.column("triceps_long"), storage.column("triceps_medial"))

    motion = tmp_path / "abduction.mot"
    assert main(["motion", "scapular-abduction", "--duration", "0.99", "--samples", "34",
                 "--out", str(motion)]) == 0
    out = tmp_path / "eals"
    assert main(["analyze", "--motion", str(motion), "--method", "eals", "--emg",
                 str(excitations), "--strings", "1", "--no-plots", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["method"].lower() == "eals"
    assert summary["solved_frames"] == summary["frames"] == 34
