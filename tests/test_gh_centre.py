"""GH centre from the whole trial and the whole model (issue 17): the robust trial fit, the
thorax-pose fit, scenario 1 as written on two seeds against the Rab et al. 2002 regression (the
measured bounds of benchmarks/README_kinematics.md), the `ik` seam and its errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.kinematics.gh_centre import (estimate_gh_trial, estimate_missing_gh,
                                              robust_spline_fit, smooth_pose)
from shoulder_mj.kinematics.gh_estimation import (estimation_errors, predict_gh_rab,
                                                  soft_tissue_artefact)
from shoulder_mj.kinematics.multisegment_ik import ThoraxPose
from shoulder_mj.kinematics.reconstruction import prepare_markers
from shoulder_mj.kinematics.motion import landmark_trajectories
from shoulder_mj.io.markers import MarkerTrajectories
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.model.skeleton import Skeleton

pytestmark = pytest.mark.filterwarnings("ignore::shoulder_mj.kinematics.motion.RangeWarning")
MEASURED = ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL", "US", "RS")


@pytest.fixture(scope="module")
def skeleton(generic_model):
    return Skeleton(generic_model)


@pytest.fixture(scope="module")
def flexion(skeleton):
    """Scenario 1's flexion: 0 → 150° in 3 s at 100 Hz, the measured markers and GH."""
    motion = preset_motion("sagittal-flexion", 3.0, 301, skeleton=skeleton)
    return landmark_trajectories(skeleton, motion, MEASURED + ("GH",))


def test_robust_fit_keeps_a_cubic_and_rejects_an_outlier_frame():
    time = np.linspace(0.0, 3.0, 301)
    cubic = np.column_stack([time**3 - time, 2.0 - time**2])
    fitted, weights = robust_spline_fit(time, cubic, 0.5)
    np.testing.assert_allclose(fitted, cubic, atol=1e-9)
    noisy = cubic + 1e-3 * np.sin(40 * time)[:, None]
    noisy[150] += 0.5  # one frame far off
    fitted, weights = robust_spline_fit(time, noisy, 0.5)
    assert weights[150] < 0.01 and np.median(weights) == 1.0
    assert np.abs(fitted - cubic).max() < 2e-3
    excluded, _ = robust_spline_fit(time, noisy, 0.5, weights=(np.arange(301) != 150) * 1.0)
    assert np.abs(excluded[150] - cubic[150]).max() < 2e-3
    with pytest.raises(InvalidParameterError, match="at least 8 frames"):
        robust_spline_fit(time[:5], cubic[:5], 0.5)


def test_constant_pose_is_kept_by_the_trial_fit():
    time = np.linspace(0.0, 2.0, 50)
    rotation = np.broadcast_to(Rotation.from_rotvec([0.3, -2.9, 0.4]).as_matrix(), (50, 3, 3))
    pose = ThoraxPose(rotation, np.tile([0.1, 0.2, 0.3], (50, 1)), ("IJ",), np.zeros((50, 1)))
    smooth = smooth_pose(pose, time, 3.0)
    np.testing.assert_allclose(smooth.rotation, rotation, atol=1e-12)
    np.testing.assert_allclose(smooth.translation, pose.translation, atol=1e-12)


def test_scenario1_as_written_on_two_seeds(flexion, skeleton, generic_model):
    """Scenario 1 as the thesis writes it (a in 1–3 cm, f uniform in (0, 4) Hz, φ in [0, 2π) per
    marker and axis), seeds 0 and 1. Measured: mean 5.6 and 11.6 mm, 95th percentile 16.8 mm,
    worst 17.6 mm; Rab et al. 2002 43.8 mm. Bounds from the 20-seed distribution
    (benchmarks/README_kinematics.md: per-trial means 3.6–11.6 mm, 95th percentile 13.1 mm,
    worst 25.0 mm; Rab 45.7 mm): each seed's mean under the issue's 13 mm, the two seeds' 95th
    percentile under 20 mm and worst under 30 mm, at least 3× better than Rab."""
    ours, rab = [], []
    for seed in (0, 1):
        artefact = soft_tissue_artefact(flexion.time, len(MEASURED),
                                        np.random.default_rng(seed), frequency=(0.0, 4.0))
        noisy = flexion.positions[:, :len(MEASURED)] + artefact
        estimate = estimate_gh_trial(MarkerTrajectories(MEASURED, flexion.time, noisy,
                                                        flexion.rate), skeleton)
        assert estimate.unconverged == 0
        m = {c: noisy[:, j] for j, c in enumerate(MEASURED)}
        ours.append(estimation_errors(flexion.marker("GH"), estimate.gh)[0])
        rab.append(estimation_errors(flexion.marker("GH"), predict_gh_rab(
            m["AC"], m["AA"], m["IJ"], m["C7"], m["PX"], m["T8"],
            generic_model.subject["shoulder_width_m"]))[0])
    ours, rab = np.array(ours), np.array(rab)
    assert np.all(ours.mean(axis=1) < 0.013)
    assert np.percentile(ours, 95) < 0.020
    assert ours.max() < 0.030
    assert ours.mean() * 3 < rab.mean()


def test_ik_seam_compares_a_measured_gh_and_rejects_unknown_estimators(flexion, skeleton):
    markers = flexion.subset(MEASURED + ("GH",))
    prepared = prepare_markers(markers, skeleton, cutoff=None)
    np.testing.assert_allclose(prepared.thorax.marker("GH"), markers.marker("GH"), atol=1e-9)
    error = np.linalg.norm(prepared.gh_estimate - markers.marker("GH"), axis=1)
    assert error.max() < 0.002  # measured without artefact: the rhythm and spline bias
    assert "frames down-weighted" in prepared.estimate.summary()
    with pytest.raises(InvalidParameterError, match="unknown GH estimator 'best'; known: "
                                                    "trial-model, per-frame"):
        estimate_missing_gh(markers, prepared.thorax, prepared.pose, skeleton, "best")
    with pytest.raises(InputFileError, match="the trial GH estimate needs US"):
        estimate_gh_trial(markers.subset(("IJ", "PX", "C7", "AC", "AA", "EM", "EL", "RS")),
                          skeleton)
    with pytest.raises(InvalidParameterError, match="rhythm weight must be >= 0"):
        estimate_gh_trial(markers, skeleton, rhythm_weight=-1.0)
