"""Multi-segment optimisation (SPEC §4, Eq 4.6, 4.8–4.9): round trips from known feasible
motions, with measured and with estimated GH, TS, AI; the thorax fit; the sensitivity against
re-solving with perturbed markers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.kinematics.multisegment_ik import (IK_LANDMARKS, MultiSegmentIK, gh_branch,
                                                    thorax_pose)
from shoulder_mj.kinematics.reconstruction import prepare_markers, reconstruct
from shoulder_mj.kinematics.motion import generate_motion, landmark_trajectories
from shoulder_mj.io.markers import MarkerTrajectories
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.model.skeleton import Skeleton

MEASURED = ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL", "US", "RS")
SHOULDER, FOREARM = slice(0, 9), slice(9, 11)
LAB_ROTATION = Rotation.from_rotvec([0.2, -0.4, 1.3]).as_matrix()
LAB_SHIFT = np.array([1.2, 0.4, 0.9])


@pytest.fixture(scope="module")
def skeleton(generic_model):
    return Skeleton(generic_model)


@pytest.fixture(scope="module")
def motion(skeleton):
    """A feasible motion away from the GH singularity, every coordinate moving."""
    start = {"gh_plane_of_elevation": 0.5, "gh_elevation": 0.35, "gh_axial_rotation": -0.3,
             "elbow_flexion": 0.2, "forearm_pronation": -0.7}
    end = {"sc_axial_rotation": 0.2, "sc_elevation": 0.15, "sc_protraction": -0.1,
           "ac_upward_rotation": 0.1, "gh_plane_of_elevation": 1.0, "gh_elevation": 1.4,
           "gh_axial_rotation": 0.4, "elbow_flexion": 1.5, "forearm_pronation": 0.7}
    return generate_motion(skeleton, start, end, 1.0, 81)


def _lab(trajectories: MarkerTrajectories) -> MarkerTrajectories:
    return MarkerTrajectories(trajectories.names, trajectories.time,
                              trajectories.positions @ LAB_ROTATION.T + LAB_SHIFT,
                              trajectories.rate)


def test_round_trip_with_every_landmark_measured(skeleton, motion):
    targets = landmark_trajectories(skeleton, motion, IK_LANDMARKS).positions
    result = MultiSegmentIK(skeleton, IK_LANDMARKS).solve(
        motion.time, targets, prescribed_values=motion.q[:, :1])
    error = np.degrees(np.abs(result.q - motion.q))
    assert error[:, SHOULDER].max() < 0.05 and error[:, FOREARM].max() < 0.1
    assert error.max() < 1e-5  # measured: exact to the solver's 10 nm stopping rule
    assert result.constraint.max() < 1e-8
    assert result.residuals.max() < 1e-7


def test_round_trip_with_gh_ts_ai_estimated_from_lab_markers(skeleton, motion):
    lab = _lab(landmark_trajectories(skeleton, motion, MEASURED))
    prepared = prepare_markers(lab, skeleton, cutoff=None, gh_estimator="per-frame")
    assert prepared.thorax.names[-3:] == ("GH", "TS", "AI")
    truth = landmark_trajectories(skeleton, motion, ("GH", "TS", "AI")).positions
    np.testing.assert_allclose(prepared.thorax.subset(("GH", "TS", "AI")).positions, truth,
                               atol=1e-9)
    np.testing.assert_allclose(prepared.lab.subset(MEASURED).positions, lab.positions,
                               atol=1e-12)
    result = reconstruct(prepared, skeleton, clavicle_axial_rotation=motion.q[:, 0]).result
    error = np.degrees(np.abs(result.q - motion.q))
    assert error[:, SHOULDER].max() < 1e-6 and error[:, FOREARM].max() < 1e-6  # measured 3e-9


def test_near_zero_elevation_the_humerus_orientation_is_recovered(skeleton):
    motion = preset_motion("scapular-abduction", 1.0, 41, skeleton=skeleton,
                           end_elevation=np.radians(60.0))
    targets = landmark_trajectories(skeleton, motion, IK_LANDMARKS).positions
    result = MultiSegmentIK(skeleton, IK_LANDMARKS).solve(
        motion.time, targets, prescribed_values=motion.q[:, :1])
    frame = skeleton.pin_model.getFrameId("humerus")

    def humerus(q):
        skeleton.landmark_positions(q, ("GH",))  # runs the forward kinematics
        return Rotation.from_matrix(skeleton.pin_data.oMf[frame].rotation)

    angle = [(humerus(a).inv() * humerus(b)).magnitude() for a, b in zip(result.q, motion.q)]
    assert max(angle) < 1e-6
    np.testing.assert_allclose(result.q[:, :6], motion.q[:, :6], atol=1e-7)
    later = motion.coordinate("gh_elevation") > np.radians(5)
    np.testing.assert_allclose(result.q[later], motion.q[later], atol=1e-6)


def test_clavicle_axial_rotation_is_invisible_to_the_markers(skeleton, motion):
    """Why sc_axial_rotation is prescribed: held at 0, every landmark still fits exactly."""
    targets = landmark_trajectories(skeleton, motion, IK_LANDMARKS).positions
    result = MultiSegmentIK(skeleton, IK_LANDMARKS).solve(motion.time, targets)
    assert result.residuals.max() < 1e-7
    np.testing.assert_array_equal(result.q[:, 0], 0.0)
    assert np.abs(result.q[:, 3:6] - motion.q[:, 3:6]).max() > np.radians(5)
    np.testing.assert_allclose(result.q[:, 6:], motion.q[:, 6:], atol=1e-7)


def test_thorax_pose_is_recovered_exactly(skeleton, motion):
    lab = _lab(landmark_trajectories(skeleton, motion, MEASURED))
    pose = thorax_pose(lab, skeleton)  # 1e-9: the model file holds 10 significant digits
    np.testing.assert_allclose(pose.rotation, np.broadcast_to(LAB_ROTATION.T, pose.rotation.shape),
                               atol=1e-9)
    np.testing.assert_allclose(pose.residuals, 0.0, atol=1e-9)
    np.testing.assert_allclose(pose.to_lab(pose.to_thorax(lab.positions)), lab.positions,
                               atol=1e-9)


def test_noisy_markers_stay_feasible_and_give_consistent_derivatives(skeleton, motion):
    rng = np.random.default_rng(0)
    targets = landmark_trajectories(skeleton, motion, IK_LANDMARKS).positions
    targets = targets + rng.normal(0.0, 0.003, targets.shape)
    result = MultiSegmentIK(skeleton, IK_LANDMARKS).solve(motion.time, targets)
    assert result.constraint.max() < 1e-8
    smooth = result.motion(skeleton)
    for q, qdot in zip(smooth.q[::10], smooth.qdot[::10]):
        assert np.abs(skeleton.constraint_jacobian(q) @ qdot).max() < 1e-10
    # least squares leaves σ² (n - p) per frame: n = 30 marker coordinates, p = 10 free - 2
    expected = 0.003 * np.sqrt(3 * (1 - 8 / 30))
    assert np.sqrt(np.mean(result.residuals**2)) == pytest.approx(expected, rel=0.05)


def test_sensitivity_predicts_re_solved_perturbations(skeleton, motion):
    rng = np.random.default_rng(1)
    ik = MultiSegmentIK(skeleton, IK_LANDMARKS, weights={"GH": 0.5, "TS": 0.3, "AI": 0.3},
                        cost_tolerance=0.0)  # solved to the displacement rule: 1e-5 m moves
    truth = landmark_trajectories(skeleton, motion, IK_LANDMARKS).positions[40]
    targets = truth + rng.normal(0.0, 0.004, truth.shape)  # a non-zero residual optimum
    optimum, _, converged = ik.solve_frame(targets, motion.q[40])
    assert converged
    sensitivity = ik.sensitivity(optimum, targets)
    assert np.all(sensitivity[0] == 0.0)  # prescribed coordinate
    for _ in range(3):
        perturbation = rng.normal(0.0, 1e-5, targets.shape)
        moved = ik.solve_frame(targets + perturbation, optimum)[0]
        predicted = sensitivity @ perturbation.ravel()
        np.testing.assert_allclose(moved - optimum, predicted,
                                   atol=2e-3 * np.abs(predicted).max())


def test_bands_scale_with_sigma(skeleton, motion):
    targets = landmark_trajectories(skeleton, motion, IK_LANDMARKS).positions[::20]
    ik = MultiSegmentIK(skeleton, IK_LANDMARKS)
    result = ik.solve(motion.time[::20], targets, prescribed_values=motion.q[::20, :1])
    small, large = ik.bands(result, targets, 0.001), ik.bands(result, targets, 0.004)
    np.testing.assert_allclose(large, 4 * small, rtol=1e-9)
    assert np.all(small[:, 1:] > 0) and np.all(small[:, 0] == 0)


def test_gh_branch_turns_a_negative_elevation_trajectory_over():
    rng = np.random.default_rng(2)
    p = np.cumsum(rng.normal(0, 0.05, 20)) + 1.0
    e = -np.linspace(0.3, 1.2, 20)
    a = np.cumsum(rng.normal(0, 0.05, 20)) - 0.5
    turned = gh_branch(np.column_stack([p, e, a]))
    assert np.all(turned[:, 1] > 0) and np.abs(np.diff(turned, axis=0)).max() < 0.3
    for before, after in zip(np.column_stack([p, e, a]), turned):
        matrices = [Rotation.from_rotvec([0, 0, x[0]]) * Rotation.from_rotvec([0, -x[1], 0])
                    * Rotation.from_rotvec([0, 0, x[2]]) for x in (before, after)]
        assert (matrices[0].inv() * matrices[1]).magnitude() < 1e-12


def test_missing_thorax_markers_are_named(skeleton, motion):
    few = landmark_trajectories(skeleton, motion, ("IJ", "C7") + MEASURED[4:])
    with pytest.raises(InputFileError, match="at least 3 non-collinear thorax markers .*; the "
                                             "markers have IJ, C7"):
        prepare_markers(few, skeleton, cutoff=None)


def test_bad_weights_and_targets_are_named(skeleton, motion):
    with pytest.raises(InvalidParameterError, match="weight of AC must be >= 0"):
        MultiSegmentIK(skeleton, IK_LANDMARKS, weights={"AC": -1.0})
    targets = landmark_trajectories(skeleton, motion, IK_LANDMARKS).positions[:3].copy()
    targets[1, IK_LANDMARKS.index("EM")] = np.nan
    with pytest.raises(InvalidParameterError, match="target EM is missing at frame 1"):
        MultiSegmentIK(skeleton, IK_LANDMARKS).solve(motion.time[:3], targets)
    with pytest.raises(InvalidParameterError, match="unknown prescribed coordinate"):
        MultiSegmentIK(skeleton, IK_LANDMARKS, prescribed=("clavicle_spin",))


def test_marker_offsets_move_the_markers_not_the_bones(generic_model, motion):
    """A subject's skin-marker points (``ShoulderModel.marker_offsets``, the subject file's
    [marker_points]): the IK matches AA's marker to the landmark moved by its offset in the
    scapula's frame, so markers made at those points are fitted exactly, while TS and AI (the
    ribcage contact) and the bones stay where the landmarks are."""
    from dataclasses import replace

    offset = np.array([0.008, -0.005, 0.002])
    placed = Skeleton(replace(generic_model, marker_offsets={"AA": offset}))
    plain = Skeleton(generic_model)
    codes = ("AC", "AA", "TS", "AI", "GH", "EM", "EL", "US", "RS")
    q = motion.q[::10]
    targets = np.array([[placed.marker_positions(qi, codes)[c] for c in codes] for qi in q])
    for qi, t in zip(q, targets):  # same bones; AA's marker off by |offset| along the scapula
        assert np.linalg.norm(t[1] - plain.landmark_positions(qi, ("AA",))["AA"]) \
            == pytest.approx(np.linalg.norm(offset), abs=1e-12)
        np.testing.assert_allclose(placed.in_body_frame(qi, "AA", t[1:2])[0], offset, atol=1e-12)
        np.testing.assert_allclose(t[2:], np.array(list(plain.landmark_positions(
            qi, codes[2:]).values())), atol=1e-12)
    time = motion.time[::10]
    fitted = MultiSegmentIK(placed, codes).solve(time, targets, prescribed_values=q[:, :1])
    assert fitted.residuals.max() < 1e-7 and np.abs(fitted.q - q).max() < 1e-5
    assert fitted.constraint.max() < 1e-8
    landmarks = MultiSegmentIK(plain, codes).solve(time, targets, prescribed_values=q[:, :1])
    assert landmarks.residuals[:, 1].max() > 2e-3  # without the offset AA cannot be met
