"""Real motion capture in (issue 12), on synthetic trials with a known answer
(``synthetic_markers``): a subject of other proportions than the generic model, research marker
sets with weighted landmark combinations, 2 mm noise, 1-3 cm soft-tissue artefacts, no forearm
markers. The IK finishes every frame, recovers the scapula within the stated error, scaling
from the markers recovers the subject's proportions, and SLS on the result solves every frame
without spikes. Figures measured at these seeds are written next to each bound."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shoulder_mj.cli.kinematics import register
from shoulder_mj.kinematics.reconstruction import (prepare_markers, reconstruct,
                                                   reconstruction_warnings)
from shoulder_mj.kinematics.motion import read_motion
from shoulder_mj.dynamics.loadsharing import LoadSharing
from shoulder_mj.io.markers import marker_definitions, write_trc
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.kinematics.scaling import scale_to_markers
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.io.storage import read_storage
from shoulder_mj.kinematics.synthetic_markers import (RESEARCH_MARKER_SET, RESEARCH_MARKERS,
                                                      synthetic_trial)

FACTORS = {"thorax": 1.08, "clavicle": 1.05, "scapula": 0.92, "humerus": 1.1, "ulna": 1.0,
           "radius": 1.0}
STANDARD = ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL")  # no forearm markers
SCAPULA_SKIN = ("AA", "TS", "AI")


def rms_segment_error(skeleton, q, truth_skeleton, truth_q, body: str) -> tuple[float, float]:
    """RMS and max angle [deg] between the reconstructed and true orientation of ``body``."""
    frame = skeleton.pin_model.getFrameId(body)

    def rotation(sk, qi):
        sk.landmark_positions(qi, ("GH",))  # runs the forward kinematics
        return Rotation.from_matrix(sk.pin_data.oMf[frame].rotation)

    angles = np.degrees([(rotation(skeleton, a).inv() * rotation(truth_skeleton, b)).magnitude()
                         for a, b in zip(q, truth_q)])
    return float(np.sqrt(np.mean(angles**2))), float(angles.max())


@pytest.fixture(scope="module")
def research_trial(generic_model):
    return synthetic_trial(generic_model, FACTORS, RESEARCH_MARKERS, RESEARCH_MARKER_SET,
                           artefact_markers=SCAPULA_SKIN, seed=1)


def test_research_set_with_scapula_artefacts_recovers_the_scapula(generic_model, research_trial):
    trial = research_trial
    definitions = marker_definitions(trial.markers.names, trial.mapping)
    model = scale_to_markers(generic_model, trial.markers, definitions).model
    skeleton = Skeleton(model)
    prepared = prepare_markers(trial.markers, skeleton, mapping=trial.mapping)
    assert prepared.pose.markers == ("IJ", "centijc7", "centpxt8")  # thorax from midpoints
    assert prepared.estimated == ()  # GH, TS, AI measured: used, not re-estimated
    reconstruction = reconstruct(prepared, skeleton)
    result = reconstruction.result
    assert reconstruction.held == {"elbow_flexion": 0.0, "forearm_pronation": 0.0}
    assert np.all(np.isfinite(result.q)) and result.constraint.max() < 1e-8
    assert result.converged.all()
    truth = Skeleton(trial.model)
    scapula = rms_segment_error(skeleton, result.q, truth, trial.motion.q, "scapula")
    humerus = rms_segment_error(skeleton, result.q, truth, trial.motion.q, "humerus")
    assert scapula[0] < 8.0  # measured 5.4° rms (max 10.6°) with 1-3 cm on AA, TS, AI
    assert humerus[0] < 5.0  # measured 3.0° rms
    lower = np.array([c.range[0] for c in model.coordinates])
    upper = np.array([c.range[1] for c in model.coordinates])
    girdle = slice(0, 6)
    assert np.all(result.q[:, girdle] >= lower[girdle] - 1e-12)
    assert np.all(result.q[:, girdle] <= upper[girdle] + 1e-12)


def test_scaling_from_markers_recovers_the_subject(generic_model):
    trial = synthetic_trial(generic_model, FACTORS, RESEARCH_MARKERS, RESEARCH_MARKER_SET,
                            duration=0.3, seed=2)  # 2 mm noise, no artefact
    scaling = scale_to_markers(generic_model, trial.markers,
                               marker_definitions(trial.markers.names, trial.mapping))
    for body in ("thorax", "scapula", "humerus"):  # measured within 0.9 %
        np.testing.assert_allclose(scaling.body_scalings[body].factors, FACTORS[body],
                                   rtol=0.015)
    # no clavicle or forearm marker: the parent's factor, said so
    np.testing.assert_array_equal(scaling.body_scalings["clavicle"].factors,
                                  scaling.body_scalings["thorax"].factors)
    assert "clavicle thorax's (no two markers on SC, AC)" in scaling.method
    assert "scapula per axis from AA-TS" in scaling.method  # the triangle and GH see 3 axes
    assert "thorax one factor from IJ-centijc7, IJ-centpxt8" in scaling.method


def test_artefacts_on_ac_aa_em_el_never_abort_the_trial(generic_model):
    """The issue's failing case: 1-3 cm on AC, AA, EM, EL used to abort at frame 39."""
    trial = synthetic_trial(generic_model, FACTORS, STANDARD, duration=0.3,
                            elevation_deg=(30.0, 70.0), artefact_markers=("AC", "AA", "EM", "EL"),
                            seed=1)
    skeleton = Skeleton(trial.model)
    prepared = prepare_markers(trial.markers, skeleton)
    assert prepared.estimated == ("GH", "TS", "AI")
    reconstruction = reconstruct(prepared, skeleton)
    result = reconstruction.result
    assert result.q.shape == (31, 11) and np.all(np.isfinite(result.q))
    assert result.constraint.max() < 1e-8
    warnings = reconstruction_warnings(prepared, reconstruction, skeleton)
    flagged = [w for w in warnings if "not converged" in w]
    assert len(flagged) == int((~result.converged).sum())  # each flagged with its residual
    assert all("kept the best feasible iterate (rms residual" in w for w in flagged)
    assert any(w.startswith("marker AA: residual above 20 mm") for w in warnings)


def test_rhythm_prior_fills_in_a_poorly_observed_girdle(generic_model):
    """No SC, TS or AI marker: the clavicle is seen through AC only; the prior fills it in."""
    trial = synthetic_trial(generic_model, dict.fromkeys(FACTORS, 1.0),
                            ("IJ", "PX", "C7", "AC", "GH", "EM", "EL"), duration=0.2, seed=3)
    skeleton = Skeleton(generic_model)
    prepared = prepare_markers(trial.markers, skeleton, cutoff=None)
    free = reconstruct(prepared, skeleton).result
    pulled = reconstruct(prepared, skeleton, scapula_prior=1e-2).result
    errors = {name: [rms_segment_error(skeleton, r.q, skeleton, trial.motion.q, name)[0]
                     for r in (free, pulled)] for name in ("clavicle", "scapula")}
    # the truth follows the rhythm; measured clavicle 12.1° -> 3.6°, scapula 5.8° -> 6.3°
    assert errors["clavicle"][1] < 0.4 * errors["clavicle"][0]
    assert errors["scapula"][1] < 8.0


def test_sls_on_the_reconstruction_solves_every_frame_without_spikes(generic_model, exported):
    trial = synthetic_trial(generic_model, dict.fromkeys(FACTORS, 1.0), RESEARCH_MARKERS,
                            RESEARCH_MARKER_SET, duration=2.0, elevation_deg=(30.0, 90.0),
                            seed=0)  # 201 frames, 2 mm noise
    skeleton = Skeleton(generic_model)
    prepared = prepare_markers(trial.markers, skeleton, mapping=trial.mapping)
    result = reconstruct(prepared, skeleton).result
    sharing = LoadSharing(generic_model, MusclePaths.from_file(exported["mjcf"]))
    motion = result.motion(skeleton)  # q smoothed at 6 Hz before differentiation
    sls = sharing.sls(motion.time, motion.q, motion.qdot, motion.qddot, strict=False)
    assert set(sls.status) == {"solved"}
    jrf = np.linalg.norm(sls.joint_reaction, axis=1)
    # spikes: measured max |Δ² JRF| 3.0 N smoothed, 10.5 N unsmoothed, 0.1 N for the truth
    assert np.abs(np.diff(jrf, 2)).max() < 8.0
    truth = trial.motion
    reference = sharing.sls(truth.time, truth.q, truth.qdot, truth.qddot)
    inner = slice(10, -10)  # the filter's ends see its padding (103 N off at the last frame)
    expected = np.linalg.norm(reference.joint_reaction, axis=1)
    np.testing.assert_allclose(jrf[inner], expected[inner], rtol=0.12)  # measured 8 %


def test_ik_command_reads_a_research_set_with_its_mapping(generic_model, research_trial,
                                                          tmp_path, capsys):
    import argparse
    from dataclasses import replace

    trial = research_trial
    short = replace(trial.markers, time=trial.markers.time[:30],
                    positions=trial.markers.positions[:30])
    write_trc(tmp_path / "trial.trc", short, units="mm")
    (tmp_path / "map.toml").write_text(
        "[markers]\ncentijc7 = { IJ = 0.5, C7 = 0.5 }\ncentpxt8 = { PX = 0.5, T8 = 0.5 }\n"
        "centelbow = { EM = 0.5, EL = 0.5 }\n")
    parser = argparse.ArgumentParser(prog="shoulder-mj")
    register(parser.add_subparsers(dest="command", required=True))
    out = tmp_path / "ik.mot"
    args = parser.parse_args(["ik", str(tmp_path / "trial.trc"), "--out", str(out), "--mapping",
                              str(tmp_path / "map.toml"), "--scale", "auto", "--hold",
                              "elbow_flexion=20", "--landmarks-out", str(tmp_path / "lm.trc")])
    args.func(args)
    motion = read_motion(out)
    np.testing.assert_allclose(np.degrees(motion.coordinate("elbow_flexion")), 20.0, atol=1e-9)
    report = (tmp_path / "ik_report.txt").read_text()
    assert "scaling: per-segment factors from" in report
    assert "centijc7 = 0.5 IJ + 0.5 C7" in report
    assert "held (no marker sees it): elbow_flexion = 20°" in report
    assert "thorax pose from: IJ, centijc7, centpxt8" in report
    residuals = read_storage(tmp_path / "ik_residuals.sto")
    assert "centelbow" in residuals.columns
    assert "lab frame, mm" in capsys.readouterr().out


def test_example_marker_sets_read_and_plug_in_gait_reconstructs(generic_model):
    from dataclasses import replace
    from pathlib import Path

    from shoulder_mj.io.markers import read_marker_mapping

    folder = Path(__file__).resolve().parents[1] / "examples" / "marker_sets"
    mappings = {p.stem: read_marker_mapping(p) for p in sorted(folder.glob("*.toml"))}
    assert set(mappings) >= {"isb_shoulder", "plug_in_gait_upper", "thorax_fixed_midpoints"}
    assert mappings["thorax_fixed_midpoints"].combinations == RESEARCH_MARKER_SET.combinations
    pig = mappings["plug_in_gait_upper"]
    trial = synthetic_trial(generic_model, dict.fromkeys(FACTORS, 1.0),
                            ("IJ", "PX", "C7", "AC", "EL", "RS", "US"), duration=0.15, seed=4)
    lab = {code: label for label, code in pig.labels.items()}
    markers = trial.markers.renamed(lab).renamed(pig.labels)  # lab labels and back
    markers = replace(markers, names=(*markers.names[:-1], "RUPA"))  # a wand: ignored
    skeleton = Skeleton(generic_model)
    prepared = prepare_markers(markers, skeleton, mapping=pig, cutoff=None)
    assert prepared.estimated == () and "RUPA" not in prepared.thorax.names
    reconstruction = reconstruct(prepared, skeleton, scapula_prior=1e-2)
    assert np.all(np.isfinite(reconstruction.result.q))
    assert reconstruction.held == {}  # RS sees the forearm, EL and RS the humerus


def test_scale_command_from_markers(generic_model, tmp_path):
    import argparse
    import json

    from shoulder_mj.cli.scaling import register as register_scale
    from shoulder_mj.kinematics.scaling import SUMMARY_FILE

    trial = synthetic_trial(generic_model, FACTORS, RESEARCH_MARKERS, RESEARCH_MARKER_SET,
                            duration=0.1, noise=0.0)
    write_trc(tmp_path / "static.trc", trial.markers, units="mm")
    (tmp_path / "map.toml").write_text(
        "[markers]\ncentijc7 = { IJ = 0.5, C7 = 0.5 }\ncentpxt8 = { PX = 0.5, T8 = 0.5 }\n"
        "centelbow = { EM = 0.5, EL = 0.5 }\n")
    parser = argparse.ArgumentParser(prog="shoulder-mj")
    register_scale(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["scale", "--from-markers", str(tmp_path / "static.trc"),
                              "--mapping", str(tmp_path / "map.toml"), "--out",
                              str(tmp_path / "out"), "--strings", "1"])
    args.func(args)
    summary = json.loads((tmp_path / "out" / SUMMARY_FILE).read_text())
    for body in ("thorax", "scapula", "humerus"):  # noise-free: to the file's 10 digits
        np.testing.assert_allclose(summary["scale_factors"][body], FACTORS[body], rtol=1e-6)
    assert "static.trc" in summary["method"]
