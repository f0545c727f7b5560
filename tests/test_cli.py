"""The command line end to end on the generic model (issue 2, items 4, 6, 7, 8)."""

from __future__ import annotations

import json

import mujoco
import pytest

from shoulder_mj.cli.main import main


def test_export_writes_the_three_files(tmp_path, capsys):
    assert main(["export", "--out", str(tmp_path), "--strings", "2"]) == 0
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "shoulder_elbow.xml"))
    # + the scapulothoracic equality tendons, their reach limits, the two backstops and their
    # brakes
    assert m.nu == 2 * 42 and m.ntendon == m.nu + 8
    for name in ("shoulder_elbow.urdf", "shoulder_elbow_gh6.xml", "shoulder_elbow_muscles.xml",
                 "scene.xml", "meshes/scapula.stl", "meshes/NOTICE"):
        assert (tmp_path / name).is_file()


def test_strings_file(tmp_path):
    spec = tmp_path / "strings.toml"
    spec.write_text("deltoid_acromial = 5\n")
    assert main(["export", "--out", str(tmp_path / "m"), "--strings-file", str(spec)]) == 0
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "m" / "shoulder_elbow.xml"))
    names = [m.tendon(i).name for i in range(m.ntendon)]
    assert sum(n.startswith("deltoid_acromial_") for n in names) == 5


def test_bad_strings_file_is_a_clear_error(tmp_path, capsys):
    spec = tmp_path / "strings.toml"
    spec.write_text("deltoid_mid = 5\n")
    assert main(["export", "--out", str(tmp_path / "m"), "--strings-file", str(spec)]) == 2
    assert "unknown muscle group 'deltoid_mid'" in capsys.readouterr().err


def test_moment_arms_json_and_plot(tmp_path, capsys):
    out = tmp_path / "ma"
    assert main(["moment-arms", "--muscle", "brachialis", "--coordinate", "elbow_flexion",
                 "--from", "0", "--to", "90", "--steps", "4", "--json", "--out", str(out)]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[0])
    assert result["angles_deg"] == pytest.approx([0, 30, 60, 90])
    means = result["group_mean_mm"]
    assert all(b > a for a, b in zip(means, means[1:]))  # flexor arm grows to 90°
    assert (out / "moment_arms_brachialis_elbow_flexion.png").stat().st_size > 10_000


def test_unknown_muscle_is_a_clear_error(tmp_path, capsys):
    assert main(["moment-arms", "--muscle", "deltoid_mid", "--out", str(tmp_path)]) == 2
    assert "unknown muscle 'deltoid_mid'" in capsys.readouterr().err


def test_view_writes_self_contained_html(tmp_path):
    html = tmp_path / "view.html"
    assert main(["view", "--html", str(html)]) == 0
    text = html.read_text()
    assert "<html" in text.lower() and len(text) > 100_000  # three.js and the scene inlined


def test_emg_process(tmp_path):
    """Amplitude-modulated noise in, normalised envelopes in [0, 1] out."""
    import numpy as np

    from shoulder_mj.io.storage import read_storage

    rng = np.random.default_rng(3)
    t = np.arange(0, 2.0, 1e-3)  # 1 kHz

    def write(name, amplitude):
        noise = rng.normal(size=(t.size, 2)) * amplitude[:, None]
        rows = ["time,EMG 1,EMG 2"] + [f"{a:.6f},{b:.8g},{c:.8g}" for a, (b, c) in zip(t, noise)]
        (tmp_path / name).write_text("\n".join(rows) + "\n")

    write("trial.csv", 0.5 + 0.4 * np.sin(2 * np.pi * 0.5 * t))
    write("mvc.csv", np.full(t.size, 1.0))
    (tmp_path / "map.toml").write_text('[channels]\n"EMG 1" = "deltoid_acromial"\n'
                                       '"EMG 2" = "biceps_long"\n')
    out = tmp_path / "excitations.sto"
    assert main(["emg", "process", str(tmp_path / "trial.csv"), "--mvc", str(tmp_path / "mvc.csv"),
                 "--map", str(tmp_path / "map.toml"), "--lowpass-hz", "4", "--out", str(out)]) == 0
    storage = read_storage(out)
    envelope = storage.column("deltoid_acromial")
    assert 0.0 <= envelope.min() and envelope.max() <= 1.0
    modulation = np.interp(storage.time, t, 0.5 + 0.4 * np.sin(np.pi * t))
    assert np.corrcoef(envelope, modulation)[0, 1] > 0.9
