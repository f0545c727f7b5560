"""GH, TS, AI estimation (SPEC §4, Eq 4.3–4.5): circle geometry against brute force, exact
recovery without artefact, frame invariance, the shift bound, the predictive method by hand,
scenario 1 at a fixed seed (the measured bounds of benchmarks/README_kinematics.md), the tracked
scapula's GH (exact, then on a real trial against its GH marker) and the sphere fit."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.io.markers import (marker_definitions, read_marker_mapping, read_markers,
                                    resolved_landmarks)
from shoulder_mj.kinematics.gh_estimation import (SHIFT_BOUND, Circle, SubjectGeometry, estimate_gh,
                                                  estimate_gh_tracked_scapula, estimation_errors,
                                                  predict_gh_rab, scapula_frame, scapula_point,
                                                  soft_tissue_artefact, sphere_fit,
                                                  sphere_intersection, trial_humerus_distances)
from shoulder_mj.kinematics.motion import landmark_trajectories
from shoulder_mj.kinematics.reconstruction import prepare_markers
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.kinematics.scaling import scale_to_markers
from shoulder_mj.model.skeleton import Skeleton

pytestmark = pytest.mark.filterwarnings("ignore::shoulder_mj.kinematics.motion.RangeWarning")
DATA = Path(__file__).parent / "data"
EXAMPLES = Path(__file__).parents[1] / "examples"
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


def test_tracked_scapula_gives_gh_exactly_and_in_any_frame(flexion, generic_model):
    """Without artefact the scapula's point is GH and the humerus distances from the trial
    are the model's: GH to 1e-9 m; a rigid motion of the markers moves GH with them."""
    codes = ("AA", "TS", "AI", "EM", "EL")
    gh = estimate_gh_tracked_scapula(*(flexion.marker(c) for c in codes), generic_model)
    np.testing.assert_allclose(gh, flexion.marker("GH"), atol=1e-9)
    rng = np.random.default_rng(4)
    noisy = [flexion.marker(c)[::10] + rng.normal(0, 0.005, (31, 3)) for c in codes]
    rotation = Rotation.from_rotvec([-0.6, 1.3, 0.2]).as_matrix()
    base = estimate_gh_tracked_scapula(*noisy, generic_model)
    moved = estimate_gh_tracked_scapula(*(p @ rotation.T - 1.5 for p in noisy), generic_model)
    np.testing.assert_allclose(moved, base @ rotation.T - 1.5, atol=1e-9)
    lm = generic_model.landmarks
    given = estimate_gh_tracked_scapula(*noisy, generic_model, (0.2, 0.2))
    for code in ("EM", "EL"):  # on the humerus circle at the distances given
        np.testing.assert_allclose(np.linalg.norm(given - noisy[codes.index(code)], axis=1),
                                   0.2, atol=1e-9)
    assert np.linalg.norm(lm["GH"] - lm["EM"]) > 0.25  # so 0.2 m is not the model's
    noisy[2][4, 1] = np.nan
    with pytest.raises(InvalidParameterError, match="AA, TS, AI, EM, EL contain NaN"):
        estimate_gh_tracked_scapula(*noisy, generic_model)


def test_scapula_point_follows_the_measured_scapula_size(flexion, generic_model):
    """The scapula's point is the model's GH on its scapula scaled to the measured TS, AA, AI
    distances: markers of a scapula 1.2 × the model's about TS put it at TS + 1.2 (GH − TS),
    where holding the model's GH in the TS-AA-AI frame would leave it 0.2 |GH − TS| short."""
    aa, ts, ai, gh = (flexion.marker(c) for c in ("AA", "TS", "AI", "GH"))
    grown = [ts + 1.2 * (p - ts) for p in (aa, ts, ai)]
    np.testing.assert_allclose(scapula_point(*grown, generic_model), ts + 1.2 * (gh - ts),
                               atol=1e-9)
    np.testing.assert_allclose(scapula_point(aa, ts, ai, generic_model), gh, atol=1e-9)


def test_sphere_fit_finds_the_centre_of_markers_on_spheres():
    rng = np.random.default_rng(6)
    centre, radii = np.array([0.1, -0.3, 0.2]), np.array([0.25, 0.31])
    directions = rng.normal(size=(40, 2, 3))
    directions /= np.linalg.norm(directions, axis=2, keepdims=True)
    fitted, fitted_radii = sphere_fit(centre + radii[:, None] * directions)
    np.testing.assert_allclose(fitted, centre, atol=1e-12)
    np.testing.assert_allclose(fitted_radii, radii, atol=1e-12)


def test_artefact_at_one_frequency_repeats_with_its_period():
    time = np.linspace(0, 3, 301)
    artefact = soft_tissue_artefact(time, 4, np.random.default_rng(1), frequency=(2.0, 2.0))
    np.testing.assert_allclose(artefact[50:], artefact[:-50], atol=1e-12)  # 0.5 s period


def test_real_subject_gh_without_gu_within_15_mm(generic_model):
    """tests/data/seth2019_FLX02_every5.trc (README there: Seth et al. 2019, CC BY 4.0): GH
    from the tracked scapula and the epicondyles, the subject scaled without `gu`, against
    `gu`: measured 8.4 mm RMS (8.4 on the full trial, benchmarks/real_subject_gh.py); the
    model's humerus (scaled by the epicondyle width alone) instead: 25.2 mm. `ik` takes this
    estimator for a missing GH when the scapula is tracked."""
    markers = read_markers(DATA / "seth2019_FLX02_every5.trc")
    mapping = read_marker_mapping(EXAMPLES / "marker_sets" / "thorax_fixed_midpoints.toml")
    definitions = marker_definitions(markers.names, mapping)
    without = {m: d for m, d in definitions.items() if m != "GH"}
    subject = scale_to_markers(generic_model, markers.subset(tuple(without)), without).model
    p = resolved_landmarks(markers, definitions)
    tracked = [p[c] for c in ("AA", "TS", "AI", "EM", "EL")]
    lm = subject.landmarks

    def rms(gh: np.ndarray) -> float:
        return float(np.sqrt(np.mean(np.sum((gh - p["GH"]) ** 2, axis=1))))

    gh = estimate_gh_tracked_scapula(*tracked, subject)
    assert rms(gh) < 0.011
    model_humerus = tuple(np.linalg.norm(lm["GH"] - lm[c]) for c in ("EM", "EL"))
    assert rms(estimate_gh_tracked_scapula(*tracked, subject, model_humerus)) > 0.02
    # `ik`'s seam: GH not measured, no AC, TS and AI measured: the same estimate
    prepared = prepare_markers(markers.subset(tuple(without)), Skeleton(subject),
                               mapping=mapping, cutoff=None)
    assert prepared.estimated == ("GH",) and prepared.estimate is None
    np.testing.assert_allclose(prepared.lab.marker("GH"), gh, atol=1e-9)


def test_subject_humerus_distances_replace_the_trials(generic_model, tmp_path):
    """Issue 28: a subject file's [gh_estimate] GH-EM, GH-EL distances (measured on another
    trial) round-trip through the file, and `ik`'s tracked-scapula estimate then puts GH at
    those distances from EM and EL instead of at the trial's mean ones."""
    from shoulder_mj.kinematics.scaling import scale_model
    from shoulder_mj.model.subject import (HumerusDistances, generic_subject, read_subject,
                                           write_subject)

    markers = read_markers(DATA / "seth2019_FLX02_every5.trc")
    mapping = read_marker_mapping(EXAMPLES / "marker_sets" / "thorax_fixed_midpoints.toml")
    without = markers.subset(tuple(m for m in marker_definitions(markers.names, mapping)
                                   if m != "GH"))
    humerus = HumerusDistances(0.262, 0.251, "ABD02.trc")
    subject = replace(generic_subject(generic_model), gh_estimate=humerus)
    read = read_subject(write_subject(tmp_path / "s.toml", subject), generic_model)
    assert read.gh_estimate == humerus
    skeleton = Skeleton(scale_model(generic_model, read))
    own = prepare_markers(without, skeleton, mapping=mapping, cutoff=None)
    given = prepare_markers(without, skeleton, mapping=mapping, cutoff=None,
                            humerus_distances=read.gh_estimate.distances)
    p = own.landmarks
    assert own.humerus_distances == pytest.approx(trial_humerus_distances(
        *(p[c] for c in ("AA", "TS", "AI", "EM", "EL")), skeleton.model))
    assert given.humerus_distances == humerus.distances
    gh = given.landmarks["GH"]
    for code, distance in zip(("EM", "EL"), humerus.distances):
        np.testing.assert_allclose(np.linalg.norm(gh - p[code], axis=1), distance, atol=1e-9)
        assert abs(np.mean(np.linalg.norm(own.landmarks["GH"] - p[code], axis=1))
                   - distance) > 0.005  # the trial's own circle is elsewhere
    with pytest.raises(InvalidParameterError, match="GH-EM, GH-EL"):
        prepare_markers(without, skeleton, mapping=mapping, cutoff=None,
                        humerus_distances=(float("nan"), 0.25))
