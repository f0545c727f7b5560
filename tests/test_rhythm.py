"""Scapulohumeral rhythm and presets (SPEC §4): the fit against Ludewig et al. 2009, the sign
conventions against the coordinate definitions, optimality of the girdle mapping, Z-Y-Z angles,
and the presets' humerus checked from landmarks alone."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.kinematics.motion import INDEPENDENT, RangeWarning, solve_dependent
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.rhythm import (LUDEWIG_2009_DEG, LUDEWIG_2009_ELEVATION_DEG, PRESETS,
                                           LudewigRhythm, RhythmMapping, clavicle_axial_rotation,
                                           elevation_path, gh_angles, isb_frames,
                                           landmark_isb_angles, preset_motion, scapular_plane)
from shoulder_mj.model.skeleton import Skeleton

pytestmark = pytest.mark.filterwarnings("ignore::shoulder_mj.kinematics.motion.RangeWarning")


@pytest.fixture(scope="module")
def skeleton(generic_model):
    return Skeleton(generic_model)


@pytest.fixture(scope="module")
def mapping(skeleton):
    return RhythmMapping(skeleton)


@pytest.fixture(scope="module")
def presets(skeleton):
    return {name: preset_motion(name, 2.0, 101, skeleton=skeleton) for name in PRESETS}


def test_quadratic_fit_stays_within_half_a_degree_of_the_table():
    rhythm = LudewigRhythm()
    for name, values in LUDEWIG_2009_DEG.items():
        fitted = [np.degrees(rhythm.angles(np.radians(e))[name])
                  for e in LUDEWIG_2009_ELEVATION_DEG]
        np.testing.assert_allclose(fitted, values, atol=0.45, err_msg=name)


def test_isb_frames_are_right_handed_and_point_where_wu_2005_says(generic_model):
    frames = isb_frames(generic_model.landmarks)
    for name, frame in frames.items():
        np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12, err_msg=name)
        assert np.linalg.det(frame) == pytest.approx(1.0), name
        x, y, z = frame.T
        assert x[1] > 0.3 and y[2] > 0.5 and z[0] > 0.5, name  # forward, up, right (thorax)
    # the ISB thorax Y leans back from this model's vertical by a few degrees (C7, T8 behind)
    assert 2.0 < np.degrees(np.arccos(frames["thorax"][2, 1])) < 10.0


@pytest.mark.parametrize("seed", range(3))
def test_implied_angles_equal_the_angles_measured_from_landmarks(mapping, skeleton, seed):
    """The rhythm's inverse mapping and the ISB angles computed from the landmarks alone
    (SC, AC, AA, TS, AI at the posture) agree: the rhythm is absolute (Wu et al. 2005)."""
    q = solve_dependent(skeleton, np.radians(np.random.default_rng(seed).uniform(-15, 15, 11)))
    implied, measured = mapping.implied_angles(q), landmark_isb_angles(skeleton, q)
    assert set(measured) == set(implied) - {"clavicle_posterior_rotation"}
    for name, value in measured.items():
        # 1e-9: the landmarks and frames come from a 10-digit model file
        assert implied[name] == pytest.approx(value, abs=1e-9), name


@pytest.mark.parametrize("coordinate, angle, sign", [
    ("sc_elevation", "clavicle_elevation", +1),
    ("sc_protraction", "clavicle_retraction", -1),
    ("sc_axial_rotation", "clavicle_posterior_rotation", +1),
    ("ac_upward_rotation", "scapula_upward_rotation", +1),
    ("ac_tilt", "scapula_posterior_tilt", +1),
    ("ac_protraction", "scapula_internal_rotation", +1),
])
def test_isb_signs_follow_the_coordinate_definitions(mapping, coordinate, angle, sign):
    q = np.zeros(11)
    q[COORDINATES.index(coordinate)] = np.radians(5.0)
    change = mapping.implied_angles(q)[angle] - mapping.implied_angles(np.zeros(11))[angle]
    assert sign * change > np.radians(2.0)


def test_girdle_is_the_constrained_least_squares_optimum(mapping, skeleton):
    elevation = np.radians(70.0)
    q = mapping.girdle(elevation)
    np.testing.assert_allclose(skeleton.constraints(q), 0.0, atol=1e-12)
    targets = mapping.desired_frames(elevation)

    frames = [skeleton.pin_model.getFrameId(b) for b in ("clavicle", "scapula")]

    def misfit(x: np.ndarray) -> float:
        pin.framesForwardKinematics(skeleton.pin_model, skeleton.pin_data,
                                    skeleton.to_pinocchio(x))
        oMf = skeleton.pin_data.oMf
        return sum(np.sum(pin.log3(t.T @ oMf[f].rotation) ** 2) for t, f in zip(targets, frames))

    tangent = np.linalg.svd(skeleton.constraint_jacobian(q)[:, :6])[2][2:]  # null space rows
    best = misfit(q)
    for direction in tangent:
        for h in (1e-3, -1e-3):
            x = q.copy()
            x[:6] += h * direction
            assert misfit(solve_dependent(skeleton, x)) > best


def test_rest_posture_is_the_rhythm_at_zero_elevation(mapping):
    """q = 0 is the girdle closest to Ludewig's absolute angles at 0° (the derivation puts it
    there), so the rhythm's changes start from it: the presets start at q = 0."""
    np.testing.assert_allclose(mapping.girdle(0.0), 0.0, atol=1e-9)  # 10-digit model file
    absolute = mapping.girdle(0.0, absolute=True)
    # all but the clavicle's axial rotation, which two landmarks do not fix: the reference
    # posture's clavicle ISB frame takes the thorax Y axis, so the optimum asks 0.74° of it
    np.testing.assert_allclose(absolute[1:6], 0.0, atol=np.radians(0.6))
    assert abs(absolute[0]) < np.radians(1.0)


def test_achieved_rhythm_reproduces_ludewig_absolute_angles(mapping, skeleton):
    """Absolute ISB angles measured from the landmarks against Ludewig et al. 2009. The girdle
    has 4 degrees of freedom on the ribcage for 6 angles: measured deviations [deg] at
    30/60/90/120° (docs/kinematics.md) — retraction -6.1/-6.0/-4.5/-4.1, elevation
    -3.5/-2.9/-0.9/+0.2, internal rotation -6.9/-5.1/-3.5/0.0, upward rotation
    +4.7/+3.1/+2.6/+0.3, posterior tilt +5.2/+4.1/+3.3/+0.8; the clavicle's posterior axial
    rotation (a change from 0°, module docstring) -0.2/-0.7/-0.3/-0.4."""
    bounds = {"clavicle_retraction": 6.6, "clavicle_elevation": 4.0,
              "clavicle_posterior_rotation": 1.2, "scapula_internal_rotation": 7.5,
              "scapula_upward_rotation": 5.2, "scapula_posterior_tilt": 5.7}
    axial_at_zero = np.degrees(LudewigRhythm().fits["clavicle_posterior_rotation"](0.0))
    q = None
    for k, elevation in enumerate(LUDEWIG_2009_ELEVATION_DEG):
        q = mapping.girdle(np.radians(elevation), q)
        measured = landmark_isb_angles(skeleton, q)
        measured["clavicle_posterior_rotation"] = mapping.implied_angles(q)[
            "clavicle_posterior_rotation"]
        for name, bound in bounds.items():
            published = LUDEWIG_2009_DEG[name][k] - (
                axial_at_zero if name == "clavicle_posterior_rotation" else 0.0)
            assert abs(np.degrees(measured[name]) - published) < bound, name
    # the symptom: upward rotation at 30° is near Ludewig's 15.5° (was 27° at 15°)
    assert np.degrees(mapping.implied_angles(mapping.girdle(np.radians(15.0)))[
        "scapula_upward_rotation"]) < 18.0


@pytest.mark.parametrize("seed", range(5))
def test_gh_angles_invert_the_z_minus_y_z_sequence(seed):
    p, e, a = np.random.default_rng(seed).uniform([-3, 0.05, -3], [3, 3.0, 3])
    rotation = Rotation.from_rotvec([0, 0, p]) * Rotation.from_rotvec([0, -e, 0]) \
        * Rotation.from_rotvec([0, 0, a])
    np.testing.assert_allclose(gh_angles(rotation.as_matrix()), [p, e, a], atol=1e-10)


def test_elevation_path_interpolates_the_rhythm(mapping, skeleton):
    path = elevation_path(mapping, 0.3, 0.0, np.radians(150))
    columns = [COORDINATES.index(c) for c in INDEPENDENT]
    for elevation in np.radians([3.1, 47.0, 149.0]):
        direct = mapping.coordinates(0.3, elevation)[columns]
        np.testing.assert_allclose(path.evaluate([elevation])[0], direct, atol=1e-8)
    h = 1e-5
    x = np.radians(80.0)
    numeric = (path.evaluate([x + h]) - path.evaluate([x - h])) / (2 * h)
    np.testing.assert_allclose(path.evaluate([x], 1), numeric, atol=1e-7)


def _humerus_rotation(skeleton, q) -> Rotation:
    """Humerus rotation from rest, fitted (Kabsch) to its landmarks GH, EM, EL."""
    codes = ("GH", "EM", "EL")
    rest = np.array(list(skeleton.landmark_positions(np.zeros(11), codes).values()))
    now = np.array(list(skeleton.landmark_positions(q, codes).values()))
    return Rotation.align_vectors(now - now.mean(0), rest - rest.mean(0))[0]


@pytest.mark.parametrize("name", list(PRESETS))
def test_presets_reach_150_degrees_in_their_plane(presets, skeleton, name):
    motion = presets[name]
    np.testing.assert_allclose(motion.q[0, :6], 0.0, atol=1e-9)  # 10-digit model file
    assert max(np.abs(skeleton.constraints(q)).max() for q in motion.q) < 1e-11
    assert _humerus_rotation(skeleton, motion.q[0]).magnitude() < 1e-9
    plane = PRESETS[name].plane_of_elevation
    plane = scapular_plane(skeleton) if plane is None else plane
    axis = np.array([np.sin(plane), -np.cos(plane), 0.0])  # horizontal, normal to the plane
    np.testing.assert_allclose(_humerus_rotation(skeleton, motion.q[-1]).as_rotvec(),
                               np.radians(150.0) * axis, atol=1e-9)
    np.testing.assert_allclose(motion.q[:, 9:], 0.0)  # elbow extended, forearm neutral


def test_preset_derivatives_match_finite_differences(presets):
    motion = presets["scapular-abduction"]
    dt = motion.time[1] - motion.time[0]
    numeric = (motion.q[2:] - motion.q[:-2]) / (2 * dt)
    np.testing.assert_allclose(motion.qdot[1:-1], numeric, atol=2e-3)


def test_rhythm_clavicle_rotation_matches_the_preset(presets, skeleton):
    motion = presets["frontal-abduction"]
    elevation = np.array([_humerus_rotation(skeleton, q).magnitude() for q in motion.q])
    np.testing.assert_allclose(clavicle_axial_rotation(skeleton, elevation),
                               motion.coordinate("sc_axial_rotation"), atol=1e-8)


def test_sagittal_flexion_flags_the_data_file_axial_range(skeleton):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RangeWarning)
        preset_motion("sagittal-flexion", 1.0, 11, skeleton=skeleton)
    messages = [str(w.message) for w in caught if issubclass(w.category, RangeWarning)]
    assert all("gh_axial_rotation" in m for m in messages)


def test_unknown_preset_lists_the_known_ones(skeleton):
    with pytest.raises(InvalidParameterError, match="known: scapular-abduction"):
        preset_motion("abduction", skeleton=skeleton)
