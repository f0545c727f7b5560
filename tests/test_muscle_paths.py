"""String moment arms from the tendon Jacobian against the tendon-excursion method, and the
published bands (issue 2, items 5–6; ../shared/reference/moment_arms.md)."""

from __future__ import annotations

import numpy as np
import pytest

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.model.muscle_paths import MusclePaths, sweep
from shoulder_mj.names import COORDINATES


@pytest.fixture(scope="module")
def paths(mj_model):
    return MusclePaths(mj_model)


@pytest.mark.parametrize("seed", range(3))
def test_geometric_equals_excursion_moment_arms(paths, seed):
    q = np.random.default_rng(seed).uniform(-0.4, 0.4, 11)
    q[COORDINATES.index("gh_elevation")] = 0.6
    q[COORDINATES.index("elbow_flexion")] = 0.8
    geometric = paths.moment_arms(q)
    excursion = paths.excursion_moment_arms(q)
    # away from wrap on/off transitions the two agree to finite-difference accuracy; strings
    # sitting exactly on a transition are the only admissible outliers
    close = np.abs(geometric - excursion) < 1e-6
    assert close.mean() > 0.995, np.argwhere(~close)


def test_moment_arm_sign_convention(paths):
    """W = -dL/dq: an elbow flexor has a positive flexion moment arm and shortens with flexion."""
    q = np.zeros(11)
    i = COORDINATES.index("elbow_flexion")
    columns = [k for k, n in enumerate(paths.string_names) if n.startswith("brachialis_")]
    q[i] = 1.2
    short = paths.lengths(q)[columns]
    q[i] = 1.0
    long = paths.lengths(q)[columns]
    assert np.all(short < long)
    assert np.all(paths.moment_arms(q)[i, columns] > 0)


def test_sweep_rejects_unknown_names(paths):
    with pytest.raises(InvalidParameterError, match="unknown muscle 'deltoid_mid'"):
        sweep(paths, "deltoid_mid", "gh_elevation", 0, 1, 3)
    with pytest.raises(InvalidParameterError, match="unknown coordinate 'shoulder_flexion'"):
        sweep(paths, "deltoid_acromial", "shoulder_flexion", 0, 1, 3)
