"""Scapulothoracic constraints and their analytic Jacobians (SPEC §1) against finite
differences and against MuJoCo's landmark sites."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from shoulder_mj.names import COORDINATES
from shoulder_mj.model.skeleton import Skeleton


@pytest.fixture(scope="module")
def skeleton(generic_model):
    return Skeleton(generic_model)


def test_rest_posture_is_feasible(skeleton):
    # 1e-9: the model file holds 10 significant digits (measured -2.2e-10, -3.5e-10 with the
    # rest posture of issue 11; Φ is dimensionless, 1e-9 is a few nanometres)
    np.testing.assert_allclose(skeleton.constraints(np.zeros(11)), 0.0, atol=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_constraint_jacobian_matches_finite_differences(skeleton, seed):
    q = np.random.default_rng(seed).uniform(-0.6, 0.6, 11)
    step = 1e-6
    numeric = np.column_stack([
        (skeleton.constraints(q + step * e) - skeleton.constraints(q - step * e)) / (2 * step)
        for e in np.eye(11)])
    np.testing.assert_allclose(skeleton.constraint_jacobian(q), numeric, atol=1e-8)


def test_constraints_depend_only_on_the_shoulder_girdle(skeleton):
    jac = skeleton.constraint_jacobian(np.full(11, 0.3))
    girdle = [COORDINATES.index(n) for n in COORDINATES[:6]]
    others = [i for i in range(11) if i not in girdle]
    assert np.all(jac[:, others] == 0.0)
    assert np.all(np.abs(jac[:, girdle]).max(axis=1) > 0.1)


def test_landmarks_agree_with_mujoco_sites(skeleton, mj_model):
    q = np.linspace(-0.5, 0.7, 11)
    d = mujoco.MjData(mj_model)
    d.qpos[:] = q
    mujoco.mj_kinematics(mj_model, d)
    for code, p in skeleton.landmark_positions(q).items():
        np.testing.assert_allclose(p, d.site_xpos[mj_model.site(f"landmark_{code}").id],
                                   atol=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_a_rescaled_copy_is_the_parsed_urdf(generic_model, seed):
    """Skeleton(model, like=...) (the subject fit's skeletons) has the joint and landmark
    placements of the model's parsed URDF to the last bit and its inertias to round-off."""
    from shoulder_mj.kinematics.scaling import scale_with_factors

    rng = np.random.default_rng(seed)
    factors = {body: rng.uniform(0.8, 1.2, 3) for body in
               ("thorax", "clavicle", "scapula", "humerus", "ulna", "radius")}
    model = scale_with_factors(generic_model, factors).model
    parsed = Skeleton(model).pin_model
    copied = Skeleton(model, like=Skeleton(generic_model)).pin_model
    assert [f.name for f in copied.frames] == [f.name for f in parsed.frames]
    for one, other in zip(copied.jointPlacements, parsed.jointPlacements):
        assert np.array_equal(one.homogeneous, other.homogeneous)
    for one, other in zip(copied.frames, parsed.frames):
        assert np.array_equal(one.placement.homogeneous, other.placement.homogeneous)
    for one, other in zip(copied.inertias, parsed.inertias):
        np.testing.assert_allclose(one.toDynamicParameters(), other.toDynamicParameters(),
                                   rtol=1e-14, atol=1e-18)
    generic = Skeleton(generic_model).pin_model  # the copy's numbers are the scaled model's
    assert not np.array_equal(copied.jointPlacements[4].homogeneous,
                              generic.jointPlacements[4].homogeneous)
