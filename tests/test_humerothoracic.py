"""Moment arms about the humerothoracic axes (dynamics.humerothoracic): equal to the tendon
Jacobian's GH moment arms mapped through the hinge axes, external rotation = the axial
coordinate's (issue 11)."""

from __future__ import annotations

import numpy as np
import pytest

from shoulder_mj.dynamics.humerothoracic import HumerothoracicMomentArms, elevation_axis
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.rhythm import preset_motion, scapular_plane
from shoulder_mj.model.skeleton import Skeleton
from tests.test_anatomy import frame_at

GH_HINGES = ("gh_plane_of_elevation", "gh_elevation", "gh_axial_rotation")
@pytest.fixture(scope="module")
def paths(mj_model):
    return MusclePaths(mj_model)


def test_equal_to_the_tendon_jacobian_through_the_hinge_axes(paths):
    """The GH hinges' moment arms are W_j = M_GH · a_j (a_j the hinge axes through GH), so
    M_GH = A⁻ᵀ W_GH: the anatomical arms from the path forces agree with the tendon Jacobian."""
    arms = HumerothoracicMomentArms(paths)
    rows = [COORDINATES.index(c) for c in GH_HINGES]
    for seed in range(3):
        q = np.random.default_rng(seed).uniform(-0.4, 0.4, 11)
        q[COORDINATES.index("gh_elevation")] = 0.9
        axis = elevation_axis(0.5)
        elevation, external = arms(q, axis)
        jacobian_arms = paths.moment_arms(q)[rows]
        hinges = np.array([paths.mj_data.xaxis[paths.mj_model.joint(c).id] for c in GH_HINGES]).T
        moments = np.linalg.solve(hinges.T, jacobian_arms)  # (3, n_strings)
        sites = paths.mj_data.site_xpos
        gh = sites[paths.mj_model.site("landmark_GH").id]
        hu = sites[paths.mj_model.site("landmark_HU").id]
        np.testing.assert_allclose(elevation, axis @ moments, atol=1e-9)
        np.testing.assert_allclose(external, -(gh - hu) @ moments / np.linalg.norm(gh - hu),
                                   atol=1e-9)


def test_external_rotation_is_the_axial_coordinate_turned(paths):
    """The axial hinge turns about the shaft: its moment arm is minus the external one."""
    arms = HumerothoracicMomentArms(paths)
    q = np.zeros(11)
    q[COORDINATES.index("gh_elevation")] = 1.1
    _, external = arms(q, elevation_axis(0.0))
    np.testing.assert_allclose(external, -paths.moment_arms(q)[
        COORDINATES.index("gh_axial_rotation")], atol=1e-9)


def test_elevation_axis_raises_the_arm():
    """A rotation about the axis turns the hanging shaft -z toward the plane's direction."""
    for plane in (0.0, 0.6, np.pi / 2):
        h = np.array([np.cos(plane), np.sin(plane), 0.0])
        assert np.cross(elevation_axis(plane), [0.0, 0.0, -1.0]) @ h == pytest.approx(1.0)


# Seth et al. 2019 thoracoscapular model (TSM), OpenSim 4.6, posed on this model's landmark
# frames at the same postures (benchmarks/moment_arms_tsm.py; output moment_arms_tsm.txt):
# group-mean moment arms [mm] at humerothoracic 15/30/60/90/120°, per motion and axis
# ("elevation": abduction in the scapular plane, flexion in the sagittal plane).
TSM_ANGLES = (15, 30, 60, 90, 120)
TSM = {
    "teres_major": {
        ("scapular-abduction", "elevation"): (-29.3, -32.9, -36.4, -35.0, -29.0),
        ("scapular-abduction", "external_rotation"): (-2.0, -2.4, -3.0, -3.0, -2.6),
        ("sagittal-flexion", "elevation"): (-36.2, -38.5, -38.0, -31.8, -21.8),
        ("sagittal-flexion", "external_rotation"): (-1.1, -0.9, -0.4, -0.1, 0.2)},
    "teres_minor": {
        ("scapular-abduction", "elevation"): (-9.6, -9.7, -9.1, -7.5, -4.9),
        ("scapular-abduction", "external_rotation"): (17.7, 18.7, 19.4, 18.1, 14.7),
        ("sagittal-flexion", "elevation"): (-2.3, -5.9, -12.7, -16.9, -17.7),
        ("sagittal-flexion", "external_rotation"): (17.0, 17.3, 15.9, 12.0, 6.6)},
    "pectoralis_major_clavicular": {
        ("scapular-abduction", "elevation"): (-12.9, -10.3, -3.6, 4.0, 12.0),
        ("scapular-abduction", "external_rotation"): (-5.8, -5.2, -3.6, -1.9, -0.0),
        ("sagittal-flexion", "elevation"): (26.2, 24.1, 13.8, -2.1, -14.7),
        ("sagittal-flexion", "external_rotation"): (-6.8, -7.4, -8.8, -9.8, -9.7)},
    "pectoralis_major_sternal": {
        ("scapular-abduction", "elevation"): (-13.5, -13.6, -11.3, -6.2, 0.9),
        ("scapular-abduction", "external_rotation"): (-7.3, -7.4, -6.6, -4.7, -2.0),
        ("sagittal-flexion", "elevation"): (10.3, 5.1, -5.6, -12.7, -15.0),
        ("sagittal-flexion", "external_rotation"): (-7.5, -8.1, -9.1, -9.6, -9.7)},
    "latissimus_dorsi_iliac": {
        ("scapular-abduction", "elevation"): (-23.3, -38.8, -50.0, -46.3, -35.1),
        ("scapular-abduction", "external_rotation"): (-1.5, -2.3, -3.1, -2.9, -2.4),
        ("sagittal-flexion", "elevation"): (-21.5, -38.0, -50.0, -46.7, -35.4),
        ("sagittal-flexion", "external_rotation"): (0.5, 1.1, 1.4, 1.4, 1.1)},
}
TSM_BAND_MM = 10.0
LATISSIMUS_PATH = pytest.mark.xfail(strict=True, reason=(
    "MoBL's iliac latissimus runs from near the lumbar midline over the scapula's inferior angle "
    "(a via point; the muscle runs over the angle, Paksoy et al. 2024), the TSM's straight up the "
    "lateral thorax: 12.9 mm more adduction arm at 30° abduction, 10.3 mm more extension arm at "
    "15° flexion; the TSM's insertion made it worse; in rotation ours is the internal rotator "
    "the cadavers show (Ackland et al. 2011), the TSM's is not (docs/passive.md)"))


@pytest.fixture(scope="module")
def standard_arms(generic_model, paths):
    """{(motion, axis): {muscle: (5,) group means [mm]}} at TSM_ANGLES."""
    skeleton = Skeleton(generic_model)
    arms = HumerothoracicMomentArms(paths)
    groups = np.array([n.rsplit("_", 1)[0] for n in paths.string_names])
    out = {}
    for motion, plane in (("scapular-abduction", scapular_plane(skeleton)),
                          ("sagittal-flexion", np.pi / 2)):
        q = preset_motion(motion, samples=151, skeleton=skeleton).q
        rows = [arms(q[frame_at(151, a)], elevation_axis(plane)) for a in TSM_ANGLES]
        for k, axis in enumerate(("elevation", "external_rotation")):
            out[motion, axis] = {m: 1e3 * np.array([r[k][groups == m].mean() for r in rows])
                                 for m in TSM}
    return out


@pytest.mark.parametrize("muscle", [
    "teres_major", "teres_minor", "pectoralis_major_clavicular", "pectoralis_major_sternal",
    pytest.param("latissimus_dorsi_iliac", marks=LATISSIMUS_PATH)])
def test_moment_arms_within_10_mm_of_the_tsm(standard_arms, muscle):
    for key, theirs in TSM[muscle].items():
        ours = standard_arms[key][muscle]
        assert np.abs(ours - theirs).max() <= TSM_BAND_MM, (key, ours.round(1), theirs)
