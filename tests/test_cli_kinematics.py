"""`shoulder-mj motion` and `shoulder-mj ik` through their argparse registration: files written,
read back, and compared with the motion that generated the markers."""

from __future__ import annotations

import argparse
import re

import numpy as np
import pytest

from shoulder_mj.choices import PRESETS
from shoulder_mj.cli.kinematics import register
from shoulder_mj.errors import InputFileError, InvalidParameterError, ShoulderModelError
from shoulder_mj.kinematics.motion import landmark_trajectories, read_motion
from shoulder_mj.io.markers import MarkerTrajectories, read_trc, write_trc
from shoulder_mj.names import COORDINATES
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.io.storage import read_storage
from shoulder_mj.kinematics.rhythm import preset_motion

MEASURED = ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL", "US", "RS")
pytestmark = pytest.mark.filterwarnings("ignore::shoulder_mj.kinematics.motion.RangeWarning")


def run(*argv: str) -> None:
    parser = argparse.ArgumentParser(prog="shoulder-mj")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    args.func(args)


def test_motion_preset_writes_a_readable_mot(tmp_path, capsys):
    out = tmp_path / "abd.mot"
    run("motion", "scapular-abduction", "--duration", "2", "--samples", "41", "--out", str(out))
    motion = read_motion(out)
    assert motion.time.size == 41 and motion.time[-1] == 2.0
    assert read_storage(out).columns[1:12] == COORDINATES
    assert (tmp_path / "abd.png").stat().st_size > 10_000
    assert "inDegrees=no" in capsys.readouterr().out


def test_motion_spec_in_degrees(tmp_path, generic_model):
    spec = tmp_path / "flex.toml"
    spec.write_text("duration_s = 1.0\nsamples = 21\n"
                    "[initial_deg]\ngh_elevation = 10\n"
                    "[final_deg]\ngh_elevation = 60\nelbow_flexion = 90\n"
                    "[final_velocity_deg_s]\nelbow_flexion = 10\n")
    out = tmp_path / "flex.mot"
    run("motion", "--spec", str(spec), "--out", str(out))
    motion = read_motion(out)
    np.testing.assert_allclose(np.degrees(motion.coordinate("gh_elevation")[[0, -1]]), [10, 60])
    np.testing.assert_allclose(np.degrees(motion.qdot[-1, COORDINATES.index("elbow_flexion")]),
                               10.0)
    skeleton = Skeleton(generic_model)
    assert max(np.abs(skeleton.constraints(q)).max() for q in motion.q) < 1e-11


def test_motion_spec_with_a_preset(tmp_path):
    spec = tmp_path / "preset.toml"
    spec.write_text('preset = "frontal-abduction"\nsamples = 11\nend_elevation_deg = 90\n')
    run("motion", "--spec", str(spec), "--out", str(tmp_path / "p.mot"), "--duration", "0.5")
    motion = read_motion(tmp_path / "p.mot")
    assert motion.time.size == 11 and motion.time[-1] == 0.5


@pytest.mark.parametrize("text, error, match", [
    ("samples = 11\n[final_deg]\nac_tilt = 5\n", InvalidParameterError, "ac_tilt is solved"),
    ("sample = 11\n", InputFileError, "unknown key 'sample'"),
    ('preset = "frontal-abduction"\n[final_deg]\ngh_elevation = 5\n', InputFileError,
     r"cannot be combined with \[final_deg\]"),
    ("[final_deg]\ngh_elevation = 'high'\n", InputFileError, "must be a number"),
])
def test_bad_motion_specs_name_the_problem(tmp_path, text, error, match):
    spec = tmp_path / "bad.toml"
    spec.write_text(text)
    with pytest.raises(error, match=match):
        run("motion", "--spec", str(spec), "--out", str(tmp_path / "x.mot"))


def test_motion_needs_a_preset_or_a_spec(tmp_path):
    with pytest.raises(ShoulderModelError, match="PRESET or --spec"):
        run("motion", "--out", str(tmp_path / "x.mot"))


@pytest.fixture(scope="module")
def flexion_trc(tmp_path_factory, generic_model):
    """Markers (mm, with a 4-frame gap in AC) of a flexion motion, and that motion."""
    folder = tmp_path_factory.mktemp("ik")
    run("motion", "sagittal-flexion", "--duration", "1", "--samples", "61",
        "--out", str(folder / "truth.mot"))
    truth = read_motion(folder / "truth.mot")
    markers = landmark_trajectories(Skeleton(generic_model), truth, MEASURED)
    positions = markers.positions.copy()
    positions[20:24, MEASURED.index("AC")] = np.nan
    write_trc(folder / "flex.trc", MarkerTrajectories(MEASURED, markers.time, positions,
                                                      markers.rate), units="mm")
    return folder, truth


def test_ik_reconstructs_the_generating_motion(flexion_trc, capsys):
    folder, truth = flexion_trc
    (folder / "weights.toml").write_text("[weights]\nTS = 0.5\nAI = 0.5\n")
    out = folder / "out" / "flex_ik.mot"
    run("ik", str(folder / "flex.trc"), "--out", str(out), "--filter", "none",
        "--weights", str(folder / "weights.toml"), "--landmarks-out",
        str(folder / "completed.trc"), "--sensitivity", "0.002", "--clavicle-rotation",
        "rhythm", "--gh-estimator", "per-frame", "--smooth", "0")
    captured = capsys.readouterr()
    assert "gaps: AC missing in frames 20-23 (4 frames)" in captured.err
    assert "ik [" not in captured.err  # the progress bar is drawn on terminals only
    motion = read_motion(out)
    later = truth.coordinate("gh_elevation") > np.radians(10)
    # measured: the AC gap filled by a spline, GH, TS, AI estimated, sc_axial_rotation from the
    # rhythm at the long-axis elevation (the preset indexes it by the rotation angle, 0.4° apart);
    # GH per frame, exact without artefact (the trial-model default is 0.2 mm off: girdle
    # 0.24°, GH angles 0.33°; test_ik_compares_a_measured_gh_with_its_estimate)
    error = np.degrees(np.abs(motion.q - truth.q))[later]
    assert error[:, :6].max() < 0.2 and error[:, 6:].max() < 0.01
    residuals = read_storage(folder / "out" / "flex_ik_residuals.sto")
    assert residuals.columns == ("time", "IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL",
                                 "US", "RS", "GH", "TS", "AI")
    assert residuals.data[:, 1:].max() < 2e-3
    landmarks = read_trc(folder / "completed.trc")  # the model's 21 landmarks, the input's mm
    assert len(landmarks.names) == 21 and landmarks.units == "mm"
    assert "\tmm\t" in (folder / "completed.trc").read_text().splitlines()[2]
    given = read_trc(folder / "flex.trc")
    for code in ("IJ", "AA", "EM", "RS"):
        np.testing.assert_allclose(landmarks.marker(code), given.marker(code), atol=2e-3)
    report = (folder / "out" / "flex_ik_report.txt").read_text()
    assert "residual per marker [mm]: rms, max" in report and "not converged" not in report
    assert "elbow_flexion at its lower bound 0° in" in report  # the truth: elbow extended
    bands = read_storage(folder / "out" / "flex_ik_sensitivity.sto")
    lower, upper = bands.column("elbow_flexion_lower"), bands.column("elbow_flexion_upper")
    assert np.all(upper > lower)
    assert (folder / "out" / "flex_ik.png").exists()


def test_ik_compares_a_measured_gh_with_its_estimate(flexion_trc, generic_model, capsys):
    folder, truth = flexion_trc
    markers = landmark_trajectories(Skeleton(generic_model), truth, MEASURED + ("GH",))
    write_trc(folder / "with_gh.trc", markers, units="mm")
    run("ik", str(folder / "with_gh.trc"), "--out", str(folder / "gh" / "g.mot"), "--filter",
        "none")
    found = re.search(r"GH measured; estimated without it \(trial-model\): distance to the "
                      r"marker mean ([\d.]+) mm, max ([\d.]+) mm", capsys.readouterr().out)
    assert found and float(found[2]) < 1.0  # measured 0.2 mm mean without artefact


def test_ik_takes_speeds_and_accelerations_from_q_at_their_own_cutoff(flexion_trc):
    """q at --smooth (6 Hz), q̇ and q̈ from q at --smooth-derivatives (default 4 Hz)."""
    folder, _ = flexion_trc
    motions, reports = [], []
    for name, extra in (("default", ()), ("six", ("--smooth-derivatives", "6"))):
        out = folder / "derivatives" / f"{name}.mot"
        run("ik", str(folder / "flex.trc"), "--out", str(out), "--filter", "none", "--no-plots",
            *extra)
        motions.append(read_motion(out))
        reports.append((folder / "derivatives" / f"{name}_report.txt").read_text())
    np.testing.assert_array_equal(motions[0].q, motions[1].q)
    assert np.abs(motions[0].qddot - motions[1].qddot).max() > 1e-3
    assert "q smoothed: zero-phase Butterworth, 6 Hz; speeds and accelerations from q smoothed " \
           "at 4 Hz" in reports[0]
    assert "from q smoothed at 6 Hz" in reports[1]


def test_ik_reports_cutoffs_and_rejects_bad_filters(flexion_trc, capsys):
    folder, _ = flexion_trc
    out = folder / "auto" / "a.mot"
    run("ik", str(folder / "flex.trc"), "--out", str(out), "--filter", "6")
    assert "  AC           6.00   6.00   6.00" in (out.parent / "a_report.txt").read_text()
    with pytest.raises(InvalidParameterError, match="give auto, none or a cut-off in Hz"):
        run("ik", str(folder / "flex.trc"), "--out", str(out), "--filter", "fast")


def test_ik_rejects_unknown_weight_landmarks(flexion_trc):
    folder, _ = flexion_trc
    (folder / "bad_weights.toml").write_text("[weights]\nHU = 2.0\n")
    with pytest.raises(InputFileError, match="'HU' is not an IK landmark"):
        run("ik", str(folder / "flex.trc"), "--out", str(folder / "b.mot"), "--weights",
            str(folder / "bad_weights.toml"))


@pytest.mark.parametrize("preset", tuple(PRESETS))
def test_default_ik_reaches_every_preset_posture(preset, generic_model, tmp_path):
    """`ik` with its defaults on exact markers of each preset places every landmark within 1 mm
    (issue 23; measured 0.71-0.78 mm, AI, the trial-model GH estimate). With sc_axial_rotation
    held at 0 instead (the earlier default), ac_tilt ends on its 40° bound and AI or RS miss by
    5.4-17.8 mm (docs/kinematics.md)."""
    skeleton = Skeleton(generic_model)
    truth = preset_motion(preset, samples=61, skeleton=skeleton)
    write_trc(tmp_path / "exact.trc", landmark_trajectories(skeleton, truth, MEASURED), "mm")
    run("ik", str(tmp_path / "exact.trc"), "--out", str(tmp_path / "ik.mot"))
    codes = tuple(generic_model.landmarks)

    def landmarks(q):
        return np.array([list(skeleton.landmark_positions(qi, codes).values()) for qi in q])

    error = np.linalg.norm(landmarks(read_motion(tmp_path / "ik.mot").q) - landmarks(truth.q),
                           axis=2)
    assert error.max() < 1e-3, f"{codes[error.max(axis=0).argmax()]}: {1e3 * error.max():.2f} mm"
