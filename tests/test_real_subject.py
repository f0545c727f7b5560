"""The real-subject chain on one second of a real trial (tests/data/seth2019_excerpt, Seth et al.
2019, CC BY 4.0; its README): the marker set of examples/marker_sets/seth2019.toml reads it."""

import argparse
from pathlib import Path

import numpy as np
import pytest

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


def _rms_mm(storage, name: str) -> float:
    return 1e3 * float(np.sqrt(np.mean(storage.column(name) ** 2)))


def test_chain_ik_scale_auto_analyze_view_on_the_excerpt(tmp_path, capsys):
    """`ik --scale auto` writes a motion and the subject it fitted; `analyze` and `view` take
    both as written (no edits), and the fit meets OpenSim's residuals on this second."""
    from shoulder_mj.cli.main import main
    from shoulder_mj.io.storage import read_storage
    from shoulder_mj.kinematics.motion import admissible_motion, read_motion
    from shoulder_mj.model.definition import load_model
    from shoulder_mj.model.skeleton import Skeleton
    from shoulder_mj.model.subject import read_subject
    from shoulder_mj.kinematics.scaling import scale_model

    motion, subject = tmp_path / "abd.mot", tmp_path / "abd_subject.toml"
    assert main(["ik", str(TRC), "--mapping", str(MARKER_SET), "--weights", str(MARKER_SET),
                 "--scale", "auto", "--out", str(motion)]) == 0
    assert subject.is_file()
    skeleton = Skeleton(scale_model(load_model(), read_subject(subject)))
    admissible_motion(skeleton, read_motion(motion, skeleton), str(motion))  # no exception
    residuals = read_storage(tmp_path / "abd_residuals.sto")
    # OpenSim 4.6 IK of the subject-scaled TSM on the full trials (issue 24): gu 8.4, ts 12.0,
    # aa 6.1, ai 19.6, epicondyles 5 mm; aa met here with the placed AA marker (10 mm with the
    # landmark as the marker point), gu at the head centre
    for name, limit in (("GH", 8.4), ("TS", 12.0), ("AI", 19.6), ("EL", 5.0), ("AA", 6.1)):
        assert _rms_mm(residuals, name) <= limit, name
    report = (tmp_path / "abd_report.txt").read_text()
    turn = float(report.split("AA-TS-AI triangle [deg]: rms ")[1].split(",")[0])
    assert turn <= 5.8  # the target is 5 deg: not met, 5.3 deg on this second (was 6.0)
    # the skin marker over AA placed on the fitted scapula: [marker_points], about 1 cm off;
    # gu stays at the head centre (subject_fit.PLACED_MARKERS)
    points = read_subject(subject).marker_points
    assert 0.005 < np.linalg.norm(points["AA"]) < 0.015 and "AA marker placed" in report
    assert set(points) == {"AA"}
    assert "0 frames not converged" in capsys.readouterr().out
    # the humerus distances ik's GH estimate took on this trial go into the subject file ...
    humerus = read_subject(subject).gh_estimate
    assert humerus.trial == str(TRC) and 0.2 < humerus.gh_el_m < humerus.gh_em_m < 0.3
    assert "GH-EM, GH-EL" in report and "this trial's mean distances" in report
    # ... and `ik --subject` of that file uses them (the report says so)
    assert main(["ik", str(TRC), "--mapping", str(MARKER_SET), "--weights", str(MARKER_SET),
                 "--subject", str(subject), "--out", str(tmp_path / "again.mot")]) == 0
    again = (tmp_path / "again_report.txt").read_text()
    assert (f"GH-EM, GH-EL {1e3 * humerus.gh_em_m:.1f}, {1e3 * humerus.gh_el_m:.1f} mm: the "
            f"subject's (--subject {subject}, measured on {TRC})") in again
    assert _rms_mm(read_storage(tmp_path / "again_residuals.sto"), "AA") <= 6.1  # its AA point

    out = tmp_path / "analysis"
    assert main(["analyze", "--motion", str(motion), "--subject", str(subject), "--out",
                 str(out), "--no-plots"]) == 0
    summary = (out / "summary.json").read_text()
    assert '"solved_frames": 100' in summary
    html = tmp_path / "view.html"
    assert main(["view", "--motion", str(motion), "--subject", str(subject), "--forces",
                 str(out / "muscle_forces.sto"), "--html", str(html)]) == 0
    assert html.stat().st_size > 0


def test_ik_scale_auto_runs_one_residual_analysis_and_no_plot(tmp_path, monkeypatch):
    """`ik --scale auto` low-passes the markers once (the residual analysis, 17 % of the
    command) for the subject fit and the IK alike, and `--no-plots` draws no figure."""
    from shoulder_mj.cli.main import main
    from shoulder_mj.kinematics import reconstruction

    filtered = []
    lowpass = reconstruction.lowpass_markers
    monkeypatch.setattr(reconstruction, "lowpass_markers",
                        lambda *args, **kwargs: filtered.append(args) or lowpass(*args, **kwargs))
    motion = tmp_path / "abd.mot"
    assert main(["ik", str(TRC), "--mapping", str(MARKER_SET), "--weights", str(MARKER_SET),
                 "--scale", "auto", "--no-plots", "--out", str(motion)]) == 0
    assert len(filtered) == 1
    assert motion.is_file() and (tmp_path / "abd_subject.toml").is_file()
    assert not motion.with_suffix(".png").exists()
    report = (tmp_path / "abd_report.txt").read_text()
    assert "low-pass cut-off [Hz] per marker" in report  # the one analysis is reported


def test_two_kg_in_the_hand_solves_every_frame_with_the_trial_subject(tmp_path):
    """SLS with 2 kg in the hand on this second, with the subject ik fitted on the whole trial:
    every frame solved (issue 24). With the levator scapulae's fibre at the mid-range rule's
    l̃_M (0.79 at rest, 0.63 on these postures) 18 of the 100 frames could not hold the scapula up;
    at the TSM's operating point (0.92 at rest, tools/derive_generic_model.py) all solve."""
    from shoulder_mj.cli.main import main

    motion, subject = tmp_path / "abd.mot", EXCERPT / "ABD02_subject.toml"
    assert main(["ik", str(TRC), "--mapping", str(MARKER_SET), "--weights", str(MARKER_SET),
                 "--subject", str(subject), "--no-plots", "--out", str(motion)]) == 0
    out = tmp_path / "loaded"
    assert main(["analyze", "--motion", str(motion), "--subject", str(subject), "--load-kg", "2",
                 "--out", str(out), "--no-plots"]) == 0
    assert '"solved_frames": 100' in (out / "summary.json").read_text()


def test_held_shrug_solves_every_frame_with_the_trial_subject(tmp_path):
    """SLS on one second of the unloaded shrug SHRUG02 with its shoulders held up (frames
    110-209), the subject ik fitted on the whole trial: every frame solved (issue 24). With the
    levator scapulae's l_M0 and l_TS set where the TSM's are at our q = 0 (l̃_M 0.79 at the
    subject's rest, the TSM's 0.89) the shrug ran it down to 0.51, where it could not hold the
    scapula up: 90 of these 100 frames failed; set at the same posture as the TSM's (the rest of
    the trials, tools/derive_generic_model.py SAME_POSTURE) it runs at 0.89 at rest, 0.58 here."""
    from shoulder_mj.cli.main import main

    motion, subject = tmp_path / "shrug.mot", EXCERPT / "SHRUG02_subject.toml"
    assert main(["ik", str(EXCERPT / "SHRUG02_excerpt.trc"), "--mapping", str(MARKER_SET),
                 "--weights", str(MARKER_SET), "--subject", str(subject), "--no-plots",
                 "--out", str(motion)]) == 0
    out = tmp_path / "shrug"
    assert main(["analyze", "--motion", str(motion), "--subject", str(subject), "--out", str(out),
                 "--no-plots"]) == 0
    assert '"solved_frames": 100' in (out / "summary.json").read_text()


def test_eals_on_the_excerpt_has_no_jump_and_the_bare_threshold_had(tmp_path):
    """EALS on this second with its own EMG (no MVC), the subject ik fitted on the whole trial:
    every frame solved and no GH reaction jump over 5 %BW between frames (issue 24). At the
    bare feasibility threshold (ε_t plus 0.001 (1 + ε_t), the margin before) the frame that sets
    ε has one feasible point, which the constraints choose, not the criterion: a spike of
    17.8 %BW there, 1.77 BW at the peak against 0.52 (loadsharing.EPSILON_MARGIN)."""
    from shoulder_mj.cli.common import model_from_args, motion_from_argument
    from shoulder_mj.cli.main import main
    from shoulder_mj.dynamics.loadsharing import EPSILON_MARGIN
    from shoulder_mj.model.skeleton import Skeleton
    from shoulder_mj.workflows.analysis import analyze

    motion, subject = tmp_path / "abd.mot", EXCERPT / "ABD02_subject.toml"
    assert main(["ik", str(TRC), "--mapping", str(MARKER_SET), "--weights", str(MARKER_SET),
                 "--subject", str(subject), "--no-plots", "--out", str(motion)]) == 0
    excitations = tmp_path / "excitations.sto"
    assert main(["emg", "process", str(EMG), "--peak-over", str(EMG), "--map",
                 str(ROOT / "examples" / "emg_maps" / "seth2019_noraxon.toml"),
                 "--lowpass-hz", "6", "--out", str(excitations)]) == 0
    model = model_from_args(argparse.Namespace(model=None, subject=str(subject)))
    frames = motion_from_argument(str(motion), Skeleton(model))

    def largest_jump(epsilon=None):
        result = analyze(model, frames, method="eals", emg=excitations, epsilon=epsilon).result
        jrf = np.linalg.norm(result.joint_reaction, axis=1)
        assert np.all(np.isfinite(jrf)), result.failures
        return float(np.max(np.abs(np.diff(jrf)))) / result.body_weight, result.epsilon

    jump, epsilon = largest_jump()
    assert jump <= 0.05
    threshold = (epsilon - EPSILON_MARGIN) / (1.0 + EPSILON_MARGIN)
    assert largest_jump(threshold + 1e-3 * (1.0 + threshold))[0] > 0.1


def test_subject_file_round_trip(tmp_path):
    """write_subject writes what read_subject reads back; the model it scales is the fit's."""
    from shoulder_mj.kinematics.scaling import scale_with_factors, scale_model
    from shoulder_mj.model.definition import Ellipsoid, load_model
    from shoulder_mj.model.subject import Subject, generic_subject, read_subject, write_subject

    model = load_model()
    generic = generic_subject(model)
    factors = {"thorax": (1.02, 1.01, 0.99), "clavicle": (1.15, 1.15, 1.15),
               "scapula": (0.95, 0.8, 0.9), "humerus": (0.86, 0.86, 0.86)}
    ribcage = Ellipsoid(model.ribcage.center + 0.003, model.ribcage.semi_axes * 1.1)
    subject = Subject(generic.gender, generic.height_m, generic.weight_kg,
                      generic.shoulder_width_m, segment_factors=factors, ribcage=ribcage,
                      marker_points={"AA": (0.0079, -0.0049, -0.0006)})
    path = write_subject(tmp_path / "s.toml", subject, "a comment\nof two lines")
    back = read_subject(path)
    assert dict(back.segment_factors) == dict(subject.segment_factors)
    assert back.segment_factors["ulna"] == factors["humerus"]  # left out: the parent's
    np.testing.assert_array_equal(back.ribcage.semi_axes, ribcage.semi_axes)
    direct = scale_with_factors(model, subject.segment_factors, subject).model
    rebuilt = scale_model(model, back)
    for code, position in direct.landmarks.items():
        np.testing.assert_array_equal(rebuilt.landmarks[code], position)
    np.testing.assert_array_equal(rebuilt.ribcage.center, ribcage.center)
    assert dict(back.marker_points) == dict(subject.marker_points)
    np.testing.assert_array_equal(rebuilt.marker_offsets["AA"], subject.marker_points["AA"])


def _edited_excerpt(path: Path, edit) -> Path:
    lines = TRC.read_text().splitlines()
    path.write_text("\n".join(edit(lines)) + "\n")
    return path


def _without_aa(lines: list[str]) -> list[str]:
    out = lines[:5]
    for k, line in enumerate(lines[5:]):
        fields = line.split("\t")
        if 20 <= k <= 50:  # aa is the 8th marker: columns 23-25
            fields[23:26] = ["", "", ""]
        out.append("\t".join(fields))
    return out


def _five_frames(lines: list[str]) -> list[str]:
    header = lines[:5]
    header[2] = header[2].replace("100\t100\t100", "100\t100\t5", 1)
    return header + lines[5:10]


@pytest.mark.parametrize(("edit", "message"), [
    (_without_aa, "cannot fill gaps longer than 10 frames or at the ends: AA frames 20-50"),
    (_five_frames, "5 samples; forward-backward filtering needs at least"),
    (lambda lines: lines[3:], "line 1: not a TRC file"),
])
def test_bad_marker_files_give_one_line_and_write_nothing(tmp_path, capsys, edit, message):
    from shoulder_mj.cli.main import main

    trc = _edited_excerpt(tmp_path / "bad.trc", edit)
    out = tmp_path / "out"
    assert main(["ik", str(trc), "--mapping", str(MARKER_SET), "--weights", str(MARKER_SET),
                 "--scale", "auto", "--out", str(out / "bad.mot")]) == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert error.startswith(f"shoulder-mj: error: {trc}") and message in error
    assert not out.exists() or not any(out.iterdir())


def test_gh_without_gu_on_the_excerpt_with_the_fitted_subject():
    """Issue 28: `gu` left out of the markers, the subject fitted to them as `ik --scale auto`
    does, then `ik`'s estimate of the missing GH (``prepare_markers`` on the markers with `gu`,
    the fitted subject) against `gu`: measured 12.6 mm RMS, 15.9 mm at worst on this second,
    where the arm stays between 50 and 130° (since the fit keeps the scapula's distance
    factors without a GH marker; before: 15.3, 20.7 mm; main before issue 28's scapula point:
    17.6 mm; the whole of ABD02: 10.2 mm, benchmarks/real_subject_gh.py)."""
    from shoulder_mj.io.markers import read_marker_mapping
    from shoulder_mj.kinematics.reconstruction import prepare_markers
    from shoulder_mj.kinematics.subject_fit import fit_subject
    from shoulder_mj.model.definition import load_model
    from shoulder_mj.model.skeleton import Skeleton

    mapping = read_marker_mapping(MARKER_SET)
    markers = read_markers(TRC, mapping)
    without = markers.subset(tuple(name for name in markers.names if name != "GH"))
    weights = read_weights(MARKER_SET, (*marker_definitions(without.names, mapping),
                                        "AA", "TS", "AI"))
    generic = load_model()
    clean = prepare_markers(without, Skeleton(generic), mapping=mapping).lab
    subject = fit_subject(generic, clean.subset(without.names), mapping, weights).scaling.model
    prepared = prepare_markers(markers, Skeleton(subject), mapping=mapping)
    distance = np.linalg.norm(prepared.gh_estimate - prepared.landmarks["GH"], axis=1)
    assert np.sqrt(np.mean(distance**2)) < 0.0135
    assert distance.max() < 0.017
    # the estimate is the one `ik` adds when gu is not in the file
    alone = prepare_markers(without, Skeleton(subject), mapping=mapping)
    assert alone.estimated == ("GH",)
    np.testing.assert_allclose(alone.thorax.marker("GH"), prepared.gh_estimate, atol=1e-9)


def _excerpt_fit():
    """The excerpt as `ik --scale auto` fits it: the markers read, the markers low-passed (lab
    frame), the mapping, the weights, the fit."""
    from shoulder_mj.kinematics.reconstruction import prepare_markers
    from shoulder_mj.kinematics.subject_fit import fit_subject
    from shoulder_mj.model.definition import load_model
    from shoulder_mj.model.skeleton import Skeleton

    mapping = read_marker_mapping(MARKER_SET)
    markers = read_markers(TRC, mapping)
    weights = read_weights(MARKER_SET, (*marker_definitions(markers.names, mapping),
                                        "AA", "TS", "AI"))
    generic = load_model()
    clean = prepare_markers(markers, Skeleton(generic), mapping=mapping).lab.subset(markers.names)
    return markers, clean, mapping, weights, fit_subject(generic, clean, mapping, weights)


def test_placed_markers_are_the_least_squares_offsets():
    """The fit places the AA marker on the scapula at the offset that leaves the smallest
    weighted residuals on the fit's frames, the postures solved with it: moving the point by
    1 mm along an axis of the scapula's frame raises them."""
    from dataclasses import replace

    from shoulder_mj.kinematics.reconstruction import prepare_markers, reconstruct
    from shoulder_mj.model.skeleton import Skeleton

    _, clean, mapping, weights, fit = _excerpt_fit()
    model = fit.scaling.model
    assert set(model.marker_offsets) == {"AA"}
    sample = type(clean)(clean.names, clean.time[fit.frames], clean.positions[fit.frames],
                         clean.rate, clean.units)

    def cost(offsets) -> float:
        skeleton = Skeleton(replace(model, marker_offsets=offsets))
        found = reconstruct(prepare_markers(sample, skeleton, mapping=mapping, cutoff=None),
                            skeleton, weights=weights).result
        w = np.array([weights.get(m, 1.0) for m in found.markers])
        return float(np.sum(w * found.residuals**2))

    best = cost(model.marker_offsets)
    for code in ("AA",):
        for axis in range(3):
            for sign in (-1.0, 1.0):
                moved = dict(model.marker_offsets)
                moved[code] = moved[code] + sign * 1e-3 * np.eye(3)[axis]
                assert cost(moved) > best, (code, axis, sign)


def test_an_estimated_gh_is_matched_to_the_head_centre_not_to_the_placed_gu():
    """A subject file whose `gu` point sits on the humerus (a [marker_points] GH entry, 10 mm
    off), on a trial without `gu`: the GH that `prepare_markers` estimates is the model's head
    centre, and the IK matches it to the GH landmark, not to the marker point (the postures as
    with no marker point for GH)."""
    from dataclasses import replace

    from shoulder_mj.kinematics.reconstruction import prepare_markers, reconstruct
    from shoulder_mj.model.skeleton import Skeleton

    markers, _, mapping, weights, fit = _excerpt_fit()
    model = fit.scaling.model
    without = markers.subset(tuple(n for n in markers.names if n != "GH"))
    solved = {}
    placed = {**model.marker_offsets, "GH": np.array([0.006, 0.0, 0.008])}
    for label, offsets in (("placed", placed), ("landmark", dict(model.marker_offsets))):
        skeleton = Skeleton(replace(model, marker_offsets=offsets))
        prepared = prepare_markers(without, skeleton, mapping=mapping)
        assert prepared.estimated == ("GH",)
        solved[label] = reconstruct(prepared, skeleton, weights=weights).result
    np.testing.assert_allclose(solved["placed"].q, solved["landmark"].q, atol=1e-12)
    np.testing.assert_allclose(solved["placed"].residuals, solved["landmark"].residuals,
                               atol=1e-12)
