"""Browser views (issue 15): stills with a posture check, animations of motions and results,
the run pages of `analyze`, and the page itself in headless Chromium (where installed)."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from shoulder_mj.view.animation import (KEYFRAMES_PER_SECOND, MotionScene, _padded_paths,
                                        animate, keyframes)
from shoulder_mj.cli.main import main
from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.dynamics.loadsharing import LoadSharing
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.view.viz import posture_report, scene_of_analysis

CHROMIUM = shutil.which("chromium-headless-shell") or shutil.which("chromium")


def described(html: str) -> dict:
    return json.loads(re.search(r'id="shoulder-mj-view">(.*?)</script>', html).group(1))


@pytest.fixture(scope="module")
def analysis(generic_model, exported):
    motion = preset_motion("scapular-abduction", duration=1.0, samples=9)
    sharing = LoadSharing(generic_model, MusclePaths.from_file(exported["mjcf"]))
    return sharing.sls(motion.time, motion.q, motion.qdot, motion.qddot, strict=False)


def test_progress_bar_draws_on_terminals_only():
    import io

    from shoulder_mj.io.progress import progress_bar

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    terminal, pipe = Terminal(), io.StringIO()
    for stream in (terminal, pipe):
        report = progress_bar("analyze sls", stream)
        for done in range(0, 11):
            report(done, 10)
    assert pipe.getvalue() == ""
    assert terminal.getvalue().startswith("\ranalyze sls [")
    assert terminal.getvalue().endswith("] 10/10  0 s\n")


def test_posture_report_says_whether_the_posture_is_feasible(generic_model):
    skeleton = Skeleton(generic_model)
    feasible, line = posture_report(skeleton, np.zeros(len(COORDINATES)))
    assert feasible and line.startswith("posture feasible: Φ_TS = ")
    q = np.zeros(len(COORDINATES))
    q[COORDINATES.index("ac_tilt")] = np.radians(20.0)  # lifts AI off the ribcage
    q[COORDINATES.index("elbow_flexion")] = np.radians(170.0)  # beyond its range
    feasible, line = posture_report(skeleton, q)
    assert not feasible
    assert "off the ribcage" in line and "elbow_flexion = 170.00°" in line


def test_animation_of_an_analysis_has_one_keyframe_per_sample(generic_model, exported,
                                                               analysis):
    scene = scene_of_analysis(analysis, generic_model, "abduction")
    view = animate(exported["mjcf"], scene)
    html = view.html()
    assert described(html) == {"frames": 9, "title": "abduction"}
    assert "tension / F<sub>max</sub>" in html and "GH reaction" in html
    assert html.count("handle_command_bytearray(new Uint8Array") > 100  # bodies, strings, ...


def test_bones_as_meshes_or_sticks_and_no_equality_tendons(exported):
    import mujoco

    from shoulder_mj.view.animation import muscle_tendons

    model = mujoco.MjModel.from_xml_path(str(exported["mjcf"]))
    assert len(muscle_tendons(model)) == model.nu < model.ntendon  # scapulothoracic tendons
    still = MotionScene(np.zeros(1), np.zeros((1, len(COORDINATES))))
    meshes = animate(exported["mjcf"], still, bones="mesh").visualizer.window.commands
    sticks = animate(exported["mjcf"], still, bones="stick").visualizer.window.commands
    paths = [{key[1] for key in commands if key[0] == "set_object"}
             for commands in (meshes, sticks)]
    assert any("scapula_bone_mesh" in p for p in paths[0])
    assert not any("_bone_mesh" in p for p in paths[1])
    assert any("scapula_bone_AA_TS" in p for p in paths[1])
    assert not any("scapulothoracic" in p for p in paths[0] | paths[1])
    with pytest.raises(InvalidParameterError, match="bones must be one of auto, mesh, stick"):
        animate(exported["mjcf"], still, bones="wire")


def test_keyframes_are_thinned_to_the_page_rate():
    time_ = np.linspace(0.0, 2.0, 401)  # 200 samples per second
    scene = keyframes(MotionScene(time_, np.zeros((401, len(COORDINATES)))))
    assert scene.time[0] == 0.0 and scene.time[-1] == 2.0
    assert np.diff(scene.time).max() <= 1.0 / KEYFRAMES_PER_SECOND + 1e-12
    assert scene.time.size <= 2 * (2 * KEYFRAMES_PER_SECOND) + 2  # 2 s, < 2 × 30 per second


def test_string_paths_drop_unused_points_and_pad_with_the_last():
    """Per frame, a string's wrap points in order without MuJoCo's unused ones (at the
    origin), padded with its last point to the longest path's length."""
    points = np.zeros((2, 6, 3))
    points[0, 1:4] = [[1, 0, 0], [2, 0, 0], [3, 0, 0]]
    points[1, 1:5] = [[4, 0, 0], [0, 0, 0], [5, 0, 0], [6, 0, 0]]
    padded = _padded_paths(points, np.array([1, 1]), np.array([3, 4]))
    assert padded.shape == (2, 3, 3)
    assert padded[0, :, 0].tolist() == [1, 2, 3] and padded[1, :, 0].tolist() == [4, 5, 6]
    short = _padded_paths(points, np.array([2, 1]), np.array([2, 4]))
    assert short[:, :, 0].tolist() == [[2, 3, 3], [4, 5, 6]]


def test_bad_scenes_are_clear_errors(generic_model, exported, tmp_path):
    with pytest.raises(InvalidParameterError, match=r"q has shape \(2, 11\), expected \(3, 11\)"):
        MotionScene(np.zeros(3), np.zeros((2, 11)))
    with pytest.raises(InvalidParameterError, match="head translations need the six-DOF"):
        animate(exported["mjcf"], MotionScene(np.zeros(1), np.zeros((1, 11)),
                                              translations=np.zeros((1, 3))))
    motion = tmp_path / "bad.mot"
    motion.write_text("bad\nendheader\ntime\tgh_elevation\n0\t0\n")
    with pytest.raises(InputFileError, match="missing sc_axial_rotation"):
        from shoulder_mj.view.viz import scene_from_files

        scene_from_files(generic_model, motion)


def test_analyze_writes_its_view_and_report_and_view_replays_the_files(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["analyze", "--motion", "sagittal-flexion", "--out", str(out)]) == 0
    for name in ("view.html", "report.html", "jrf.png", "group_forces.png",
                 "glenoid_stability.png"):
        assert (out / name).is_file(), name
    report = (out / "report.html").read_text()
    assert 'href="view.html"' in report and '<img src="jrf.png"' in report
    page = tmp_path / "pages" / "replay.html"
    page.parent.mkdir()
    assert main(["view", "--motion", str(out / "muscle_forces.sto"), "--forces",
                 str(out / "muscle_forces.sto"), "--reaction", str(out / "joint_reaction.sto"),
                 "--html", str(page)]) == 0
    assert sorted(p.name for p in page.parent.iterdir()) == ["replay.html"]  # only the page
    assert described(page.read_text())["frames"] == described(
        (out / "view.html").read_text())["frames"]


def test_live_view_without_a_terminal_serves_until_interrupted(tmp_path):
    server = subprocess.Popen([sys.executable, "-m", "shoulder_mj.cli.main", "view"],
                              stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        while not (lines and lines[-1].startswith("no terminal")) and len(lines) < 8:
            lines.append(server.stdout.readline())  # meshcat prints its URL too
        assert lines[0].startswith("posture feasible")
        assert any(line.startswith("meshcat is serving the view at http://") for line in lines)
        assert lines[-1].startswith("no terminal: serving until interrupted (Ctrl-C)")
    finally:
        server.send_signal(2)  # Ctrl-C
        _, errors = server.communicate(timeout=60)
    assert "Traceback" not in errors and "EOFError" not in errors


def headless_chromium(profile: Path) -> list[str]:
    """The command line that runs this machine's Chromium headless, whichever it is: the
    headless shell, or the full browser, which without --headless exits for want of an X
    display. Skips, with Chromium's own words, where none can start headless."""
    if CHROMIUM is None:
        pytest.skip("no Chromium (Debian: chromium-headless-shell or chromium) to open the page")
    # no --disable-gpu: the full browser then never finishes a screenshot of the WebGL page
    # (measured: killed after 150 s; 34 s without it on a loaded machine)
    flags = [CHROMIUM, "--headless", "--no-sandbox", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={profile}", "--use-angle=swiftshader",
             "--enable-unsafe-swiftshader", "--window-size=800,600"]
    try:
        probe = subprocess.run([*flags, "--dump-dom", "about:blank"], capture_output=True,
                               text=True, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.skip(f"{CHROMIUM} did not start headless within 60 s")
    if probe.returncode != 0 or "<html" not in probe.stdout:
        last = (probe.stderr.strip().splitlines() or ["no output"])[-1]
        pytest.skip(f"{CHROMIUM} cannot run headless here: {last}")
    return flags


def test_page_in_headless_chromium_has_its_frames_and_is_not_blank(generic_model, exported,
                                                                  analysis, tmp_path):
    from shoulder_mj.io.figures import pyplot

    html = animate(exported["mjcf"], scene_of_analysis(analysis, generic_model, "x")).html()
    probe = ("<script>window.addEventListener('load', () => setTimeout(() => {"
             "const a = viewer.animator; a.pause(); a.seek(a.duration * 0.7);"
             "const n = Math.max(...a.actions.map(x => Math.max(...x._clip.tracks.map("
             "t => t.times.length))));"
             "document.title = JSON.stringify({frames: n, duration: a.duration}); }, 1500));"
             "</script></body>")
    page = tmp_path / "probe.html"
    page.write_text(html.replace("</body>", probe, 1))
    flags = headless_chromium(tmp_path / "profile")
    dom = subprocess.run([*flags, "--virtual-time-budget=10000", "--dump-dom", str(page)],
                         capture_output=True, text=True, timeout=300).stdout
    state = json.loads(re.search(r"<title>(.*?)</title>", dom).group(1))
    assert state["frames"] == 9 and state["duration"] == pytest.approx(1.0, abs=1e-6)
    shot = tmp_path / "shot.png"
    # 3 s of the page's virtual time: the seek above is at 1.5 s; the 10 s of the first run,
    # each frame drawn by SwiftShader on the CPU, outlasted the 300 s timeout on a loaded machine
    subprocess.run([*flags, "--virtual-time-budget=3000", f"--screenshot={shot}", str(page)],
                   capture_output=True, timeout=300, check=True)
    pixels = pyplot().imread(shot)[..., :3]
    assert pixels.std() > 0.05  # not one flat colour
