"""GH, TS, AI estimation (SPEC §4, Eq 4.3–4.5): circle geometry against brute force, exact
recovery without artefact, frame invariance, the shift bound, the predictive method by hand, and
scenario 1 at a fixed seed (the measured bounds of benchmarks/README_kinematics.md)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.kinematics.gh_estimation import (SHIFT_BOUND, Circle, SubjectGeometry, estimate_gh,
                                                  estimation_errors, predict_gh_rab,
                                                  soft_tissue_artefact, scapula_frame,
                                                  sphere_intersection)
from shoulder_mj.kinematics.motion import landmark_trajectories
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.model.skeleton import Skeleton

pytestmark = pytest.mark.filterwarnings("ignore::shoulder_mj.kinematics.motion.RangeWarning")
CODES = ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL", "US", "RS", "GH", "TS", "AI")


@pytest.fixture(scope="module")
def skeleton(generic_model):
    return Skeleton(generic_model)


@pytest.fixture(scope="module")
def geometry(generic_model):
    return SubjectGeometry.from_model(generic_model)


@pytest.fixture(scope="module")
def flexion(skeleton):
    """Landmarks of the scenario 1 flexion: 0 → 150° in 3 s at 100 Hz."""
    motion = preset_motion("sagittal-flexion", 3.0, 301, skeleton=skeleton)
    return landmark_trajectories(skeleton, motion, CODES)


def test_sphere_intersection_points_are_at_both_distances():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    circle = sphere_intersection(a, b, 1.5, 1.2)
    points = circle.points(rng.uniform(0, 2 * np.pi, (5, 7)))
    np.testing.assert_allclose(np.linalg.norm(points - a[:, None], axis=2), 1.5)
    np.testing.assert_allclose(np.linalg.norm(points - b[:, None], axis=2), 1.2)


def test_distance_to_a_circle_matches_dense_sampling():
    rng = np.random.default_rng(1)
    normal = rng.normal(size=(3, 3))
    circle = Circle(rng.normal(size=(3, 3)), normal / np.linalg.norm(normal, axis=1)[:, None],
                    np.array([0.3, 1.0, 2.0]))
    points = rng.normal(size=(3, 4, 3))
    distance, nearest = circle.closest(points)
    dense = circle.points(np.broadcast_to(np.linspace(0, 2 * np.pi, 200001), (3, 200001)))
    brute = np.min(np.linalg.norm(points[:, :, None] - dense[:, None], axis=3), axis=2)
    np.testing.assert_allclose(distance, brute, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(points - nearest, axis=2), distance, atol=1e-12)


def test_markers_without_artefact_give_gh_ts_ai_exactly(flexion, geometry):
    m = flexion.marker
    estimate = estimate_gh(m("AC"), m("AA"), m("EM"), m("EL"), geometry)
    for code, value in (("GH", estimate.gh), ("TS", estimate.ts), ("AI", estimate.ai)):
        np.testing.assert_allclose(value, m(code), atol=1e-9, err_msg=code)
    np.testing.assert_allclose(estimate.gap, 0.0, atol=1e-9)


def test_estimate_does_not_depend_on_the_frame(flexion, geometry):
    rng = np.random.default_rng(2)
    noisy = {c: flexion.marker(c)[::10] + rng.normal(0, 0.005, (31, 3))
             for c in ("AC", "AA", "EM", "EL")}
    rotation = Rotation.from_rotvec([0.4, -1.1, 0.7]).as_matrix()
    shift = np.array([0.5, -2.0, 1.0])
    base = estimate_gh(*noisy.values(), geometry)
    moved = estimate_gh(*(p @ rotation.T + shift for p in noisy.values()), geometry)
    np.testing.assert_allclose(moved.gh, base.gh @ rotation.T + shift, atol=1e-9)
    np.testing.assert_allclose(moved.ai, base.ai @ rotation.T + shift, atol=1e-9)


def test_shift_closes_the_gap_up_to_its_bound(flexion, geometry):
    rng = np.random.default_rng(3)
    m = {c: flexion.marker(c) + rng.normal(0, 0.02, flexion.marker(c).shape)
         for c in ("AC", "AA", "EM", "EL")}
    e = estimate_gh(m["AC"], m["AA"], m["EM"], m["EL"], geometry)
    assert e.bound_active.any() and not e.bound_active.all()
    size = np.linalg.norm(e.shift, axis=1)
    np.testing.assert_allclose(size, np.minimum(e.gap, SHIFT_BOUND), atol=1e-12)
    apart = np.linalg.norm(e.scapula_estimate - e.humerus_estimate, axis=1)
    np.testing.assert_allclose(apart, np.maximum(e.gap - SHIFT_BOUND, 0.0), atol=1e-9)
    free = ~e.bound_active
    np.testing.assert_allclose(e.gh[free], e.scapula_estimate[free], atol=1e-12)
    # where the AC and AA spheres meet, the scapula estimate is at the subject's distances
    meet = sphere_intersection(m["AC"], m["AA"], geometry.gh_from_ac, geometry.gh_from_aa
                               ).radius > 0
    assert meet.mean() > 0.5
    for code, distance in (("AC", geometry.gh_from_ac), ("AA", geometry.gh_from_aa)):
        np.testing.assert_allclose(np.linalg.norm(e.scapula_estimate - m[code], axis=1)[meet],
                                   distance, atol=1e-9)


def test_error_grows_linearly_with_small_artefacts(flexion, geometry):
    """No bias: the estimate is continuous in the data, error ∝ artefact amplitude."""
    errors = []
    for scale in (1e-4, 1e-3):
        artefact = soft_tissue_artefact(flexion.time, 4, np.random.default_rng(5),
                                        amplitude=(0.01 * scale, 0.03 * scale))
        m = [flexion.marker(c) + artefact[:, j] for j, c in enumerate(("AC", "AA", "EM", "EL"))]
        errors.append(estimation_errors(flexion.marker("GH"), estimate_gh(*m, geometry).gh)[0])
    np.testing.assert_allclose(errors[1], 10 * errors[0], rtol=0.05, atol=1e-7)


def test_rab_offset_is_17_percent_of_shoulder_width_below_the_acromion(generic_model):
    lm = generic_model.landmarks
    codes = ("AC", "AA", "IJ", "C7", "PX", "T8")
    width = generic_model.subject["shoulder_width_m"]
    rotation = Rotation.from_rotvec([0.3, 0.2, -2.0]).as_matrix()
    rest = predict_gh_rab(*(lm[c][None] for c in codes), width)[0]
    moved = predict_gh_rab(*(lm[c][None] @ rotation.T + 1.0 for c in codes), width)[0]
    np.testing.assert_allclose(moved, rotation @ rest + 1.0, atol=1e-12)
    offset = rest - (lm["AC"] + lm["AA"]) / 2
    assert np.linalg.norm(offset) == pytest.approx(0.17 * width)
    assert offset[2] < -0.95 * np.linalg.norm(offset)  # downward in the thorax


def test_artefact_respects_its_amplitude_and_frequency_bounds():
    time = np.linspace(0, 10, 10001)
    artefact = soft_tissue_artefact(time, 6, np.random.default_rng(0))
    peak = np.abs(artefact).max(axis=0)
    assert np.all(peak <= 0.03) and np.all(peak >= 0.0099)
    spectrum = np.abs(np.fft.rfft(artefact[:, 0, 0]))
    assert np.fft.rfftfreq(time.size, time[1])[np.argmax(spectrum)] < 4.0


def test_scenario1_at_a_fixed_seed(flexion, generic_model, geometry):
    """Measured, not the thesis's 5 mm: with 1–3 cm independent artefacts on every marker our
    estimate is 41 mm off on average (benchmarks/README_kinematics.md), like Rab et al. 2002:
    the epicondyles pin GH down poorly along the scapula circle (error ≈ 3 × artefact); the
    trial model of gh_centre does better (tests/test_gh_centre.py)."""
    measured = ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL", "US", "RS")
    artefact = soft_tissue_artefact(flexion.time, len(measured), np.random.default_rng(0))
    m = {c: flexion.marker(c) + artefact[:, j] for j, c in enumerate(measured)}
    ours = estimate_gh(m["AC"], m["AA"], m["EM"], m["EL"], geometry,
                       first_guess=m["AC"][0] + generic_model.landmarks["GH"]
                       - generic_model.landmarks["AC"]).gh
    rab = predict_gh_rab(m["AC"], m["AA"], m["IJ"], m["C7"], m["PX"], m["T8"],
                         generic_model.subject["shoulder_width_m"])
    ours_distance, ours_nrmse = estimation_errors(flexion.marker("GH"), ours)
    rab_distance, _ = estimation_errors(flexion.marker("GH"), rab)
    assert 0.030 < ours_distance.mean() < 0.050
    assert 0.030 < rab_distance.mean() < 0.050
    assert np.median(ours_nrmse) < 0.0


def test_frames_with_gh_on_the_ac_aa_line_borrow_the_nearest_turn(generic_model, geometry):
    """AC and AA spheres that do not meet (AA pulled 5 cm out along AC→AA in frames 2 and 3)
    put GH on the AC–AA line, where the scapula's turn about it is undefined: those frames
    take it from the nearest frame that has one (finite TS, AI at their reference distances
    from AC), and GH on the line in every frame is refused."""
    lm = generic_model.landmarks
    ac, aa, em, el = (np.repeat(lm[c][None], 6, axis=0) for c in ("AC", "AA", "EM", "EL"))
    axis = (lm["AA"] - lm["AC"]) / np.linalg.norm(lm["AA"] - lm["AC"])
    aa[2:4] += 0.05 * axis
    estimate = estimate_gh(ac, aa, em, el, geometry)
    assert np.isfinite(estimate.ts).all() and np.isfinite(estimate.ai).all()
    on_line = estimate.gh[2:4] - ac[2:4]
    assert np.linalg.norm(np.cross(on_line, axis), axis=1).max() < 1e-9
    turned = scapula_frame(ac, aa, estimate.gh)
    np.testing.assert_allclose(turned[2], turned[1], atol=1e-12)
    np.testing.assert_allclose(turned[3], turned[4], atol=1e-12)
    for landmark, estimated in (("TS", estimate.ts), ("AI", estimate.ai)):
        np.testing.assert_allclose(np.linalg.norm(estimated - ac, axis=1),
                                   np.linalg.norm(lm[landmark] - lm["AC"]), rtol=1e-9)
    with pytest.raises(InvalidParameterError, match="AC-AA line in every frame"):
        scapula_frame(ac[2:4], aa[2:4], estimate.gh[2:4])


def test_missing_samples_are_rejected(geometry):
    points = np.zeros((3, 3))
    points[1, 0] = np.nan
    with pytest.raises(InvalidParameterError, match="NaN"):
        estimate_gh(points, points + 1, points + 2, points + 3, geometry)
