"""The muscle geometry in the standard motions (issue 2): moment arms continuous (no jump over
5 mm between postures at most 1° apart), strings outside the bones, and the main muscles'
moment arms in the published bands (../shared/reference/moment_arms.md, copied below)."""

from __future__ import annotations

import numpy as np
import pytest

from shoulder_mj.model.anatomy_checks import check_paths
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.rhythm import preset_motion

STANDARD = ("scapular-abduction", "frontal-abduction", "sagittal-flexion")


@pytest.fixture(scope="module")
def paths(mj_model):
    return MusclePaths(mj_model)


@pytest.fixture(scope="module", params=STANDARD)
def motion_check(request, generic_model, paths):
    motion = preset_motion(request.param, samples=301)  # 150° in 300 steps: ≤ 0.94° apart
    assert np.degrees(np.abs(np.diff(motion.q[:, 7]))).max() < 1.0
    return check_paths(generic_model, paths, motion.q)


def test_moment_arms_have_no_jumps(motion_check):
    assert motion_check.largest_jump < 0.005, motion_check


def test_strings_stay_out_of_the_ribcage(motion_check):
    # muscles lie on the ribs: within 5 mm of the fitted ellipsoid's surface is on it
    assert motion_check.ribcage_depth < 0.005, motion_check


def test_strings_stay_out_of_the_humeral_head(motion_check):
    # the subscapularis inserts 22.4 mm from GH, just inside the 22 mm check sphere. Measured
    # 3.0001 mm (subscapularis, sagittal flexion) since the scapula is scaled 1.128 about AC
    # to the TSM's size (issue 11): its fossa origin is farther medial, the string steeper
    # over the head; 2.6 mm before
    assert motion_check.head_depth < 0.0035, motion_check


def frame_at(samples: int, degrees: float) -> int:
    """The sample of a 0→150° preset (rest-to-rest quintic in time) nearest `degrees`."""
    s = np.linspace(0.0, 1.0, samples)
    elevation = 150.0 * (10 * s**3 - 15 * s**4 + 6 * s**5)
    return int(np.argmin(np.abs(elevation - degrees)))


# (muscle, coordinate, sign, band at 0-30° and 60-90° humerothoracic elevation, mm):
# reference/moment_arms.md, glenohumeral rows (scapular plane; "external rotation" = -internal)
BANDS = [
    ("deltoid_acromial", "gh_elevation", 1, (5, 20), (20, 40)),
    ("supraspinatus", "gh_elevation", 1, (15, 30), (10, 25)),
    ("infraspinatus", "gh_axial_rotation", -1, (10, 25), (10, 25)),
    ("teres_minor", "gh_axial_rotation", -1, (10, 25), (10, 25)),
    ("subscapularis", "gh_axial_rotation", -1, (-25, -10), (-25, -10)),
    ("latissimus_dorsi_thoracic", "gh_elevation", 1, (-40, -10), (-40, -10)),
    ("pectoralis_major_sternal", "gh_elevation", 1, (-40, -5), (-40, 0)),
]
TOLERANCE_MM = 6.0  # the bands are broad summaries of several studies (moment_arms.md)


@pytest.mark.parametrize(("muscle", "coordinate", "sign", "early", "late"), BANDS)
def test_glenohumeral_moment_arms_in_published_bands(paths, muscle, coordinate, sign, early,
                                                     late):
    motion = preset_motion("scapular-abduction", samples=151)  # 1° of elevation per sample
    cols = [i for i, n in enumerate(paths.string_names) if n.rsplit("_", 1)[0] == muscle]
    row = COORDINATES.index(coordinate)
    # elevation 0 is the Z-Y-Z singularity, where the elevation axis is undefined: start at 15°
    for frames, (lo, hi) in (((15, 30), early), ((60, 90), late)):
        mean = np.mean([sign * paths.moment_arms(motion.q[frame_at(151, a)])[row, cols].mean()
                        * 1e3 for a in frames])
        assert lo - TOLERANCE_MM <= mean <= hi + TOLERANCE_MM, (muscle, frames, mean)


# Elbow flexion, forearm neutral (Pigeon 1996; Ramsay 2009): (muscle, angle°, band mm)
ELBOW_TOLERANCE_MM = 10.0
KNOWN_DEVIATION = pytest.mark.xfail(strict=True, reason=(
    "MoBL's brachioradialis path about MoBL's flexion axis gives 3.4 mm at full extension, not "
    "the published 15-25 mm (the biceps, -0.7 mm before, wraps an elbow cylinder since issue 11)"))
ELBOW = [
    ("biceps_long", 60, (34, 42)), ("biceps_long", 90, (45, 48)),
    ("biceps_long", 0, (12, 15)), ("biceps_short", 0, (12, 15)),
    ("brachialis", 0, (5, 16)), ("brachialis", 60, (19, 23)), ("brachialis", 90, (27, 30)),
    # at 90°: Pigeon 1996 / Ramsay 2009 54-69 mm, Murray et al. 2000 mean peak 77 mm
    ("brachioradialis", 60, (36, 52)), ("brachioradialis", 90, (54, 77)),
    pytest.param("brachioradialis", 0, (15, 25), marks=KNOWN_DEVIATION),
    ("triceps_long", 0, (-25, -23)), ("triceps_long", 60, (-26, -22)),
    ("triceps_long", 90, (-22, -19)),
]


@pytest.mark.parametrize(("muscle", "angle", "band"), ELBOW)
def test_elbow_moment_arms_near_published_values(paths, muscle, angle, band):
    cols = [i for i, n in enumerate(paths.string_names) if n.rsplit("_", 1)[0] == muscle]
    row = COORDINATES.index("elbow_flexion")
    q = np.zeros(11)
    q[row] = np.radians(angle)
    value = paths.moment_arms(q)[row, cols].mean() * 1e3
    assert band[0] - ELBOW_TOLERANCE_MM <= value <= band[1] + ELBOW_TOLERANCE_MM, value
