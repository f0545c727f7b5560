"""Passive joint stops (model.passive): the moment's sign, smoothness and slope, the data
file's stops and their errors, inverse dynamics net of them, the extended elbow carried by its
stop in load sharing, and the same stops simulated by MuJoCo."""

from __future__ import annotations

import dataclasses
import tomllib
from importlib import resources

import numpy as np
import pytest

from shoulder_mj.errors import ModelDataError
from shoulder_mj.dynamics.inverse_dynamics import InverseDynamics
from shoulder_mj.dynamics.loadsharing import LoadSharing
from shoulder_mj.model.definition import model_from_dict
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.names import COORDINATES
from shoulder_mj.model.passive import (STOP_CONTACT, JointStop, passive_moments, resting_stops,
                                       smooth_step, stop_directions)
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.model.skeleton import Skeleton

ELBOW = COORDINATES.index("elbow_flexion")
STOP = JointStop("elbow_flexion", 0.0, 2.5, 300.0, 0.04, 2.0, "test")


def test_moment_is_zero_inside_and_restoring_beyond():
    q = np.linspace(STOP.lower, STOP.upper, 101)
    assert np.all(STOP.moment(q, np.zeros_like(q)) == 0.0)
    assert STOP.moment(-0.1, 0.0) > 0.0  # pushes back toward the range
    assert STOP.moment(STOP.upper + 0.1, 0.0) < 0.0
    # beyond the transition: a spring of stiffness K from the limit
    assert STOP.moment(-0.1, 0.0) == pytest.approx(300.0 * 0.1)
    assert STOP.moment(STOP.upper + 0.1, 0.0) == pytest.approx(-300.0 * 0.1)


def test_damping_opposes_the_rate_only_beyond_a_limit():
    assert STOP.moment(1.0, 5.0) == 0.0
    assert STOP.moment(-0.1, 1.0) == pytest.approx(300.0 * 0.1 - 2.0)
    assert STOP.moment(STOP.upper + 0.1, -1.0) == pytest.approx(-300.0 * 0.1 + 2.0)


@pytest.mark.parametrize("at", [0.0, -0.04, 2.5, 2.54])  # both ends of both transitions
def test_moment_is_twice_continuously_differentiable(at):
    """First and second finite differences agree from both sides of the step's ends."""
    h = 1e-6

    def derivatives(x, side):
        f = [STOP.moment(x + side * k * h, 0.0) for k in range(3)]
        return side * (f[1] - f[0]) / h, (f[2] - 2 * f[1] + f[0]) / h**2

    left, right = derivatives(at, -1.0), derivatives(at, 1.0)
    assert left[0] == pytest.approx(right[0], abs=300.0 * 1e-3)
    assert left[1] == pytest.approx(right[1], abs=300.0 / 0.04 * 1e-2)


def test_smooth_step_ends():
    np.testing.assert_allclose(smooth_step(np.array([-1.0, 0.0, 0.5, 1.0, 2.0])),
                               [0.0, 0.0, 0.5, 1.0, 1.0])


def test_generic_model_has_cited_elbow_and_forearm_stops(generic_model):
    stops = {s.coordinate: s for s in generic_model.joint_stops}
    assert sorted(stops) == ["elbow_flexion", "forearm_pronation"]
    elbow, forearm = stops["elbow_flexion"], stops["forearm_pronation"]
    assert np.degrees([elbow.lower, elbow.upper]) == pytest.approx([0.0, 150.0])
    assert np.degrees([forearm.lower, forearm.upper]) == pytest.approx([-80.0, 80.0])
    assert all("Greene & Heckman 1994" in s.source for s in stops.values())
    # 10 N m within 2 deg beyond full extension (the data file's stiffness and transition)
    assert elbow.moment(np.radians(-2.0), 0.0) == pytest.approx(10.0)


@pytest.fixture()
def data():
    text = (resources.files("shoulder_mj") / "data" / "generic_model.toml").read_text()
    return tomllib.loads(text)


@pytest.mark.parametrize("field, value, message", [
    ("limits_deg", [-5.0, 150.0], "inside the range 0..150"),
    ("limits_deg", [30.0, 10.0], "must be increasing"),
    ("stiffness_nm_per_deg", -1.0, "'stiffness_nm_per_deg' must be positive"),
    ("transition_deg", 0.0, "'transition_deg' must be positive"),
    ("damping_nms_per_deg", -0.1, "'damping_nms_per_deg' must not be negative"),
])
def test_bad_stop_data_is_named(data, field, value, message):
    data["passive_limits"]["elbow_flexion"][field] = value
    with pytest.raises(ModelDataError, match=message) as info:
        model_from_dict(data, "bad_model.toml")
    assert "passive limits of 'elbow_flexion'" in str(info.value)


def test_unknown_stop_coordinate_is_named(data):
    data["passive_limits"]["wrist_flexion"] = data["passive_limits"]["elbow_flexion"]
    with pytest.raises(ModelDataError, match="'wrist_flexion': unknown coordinate"):
        model_from_dict(data, "bad_model.toml")


def test_resting_and_directions():
    q = np.zeros(11)
    q[ELBOW] = STOP_CONTACT * 0.5
    assert resting_stops([STOP], q).tolist() == [True, False]
    q[ELBOW] = 1.0
    assert resting_stops([STOP], q).tolist() == [False, False]
    directions = stop_directions([STOP])
    assert directions[ELBOW].tolist() == [1.0, -1.0] and np.abs(directions).sum() == 2.0


@pytest.fixture(scope="module")
def skeleton(generic_model):
    return Skeleton(generic_model)


def test_inverse_dynamics_is_net_of_the_passive_moments(generic_model, skeleton):
    """Beyond full extension (-3°) the stop supplies K·3° of the flexion torque."""
    q = np.zeros((2, 11))
    q[:, ELBOW] = np.radians([-3.0, 40.0])
    zero = np.zeros_like(q)
    result = InverseDynamics(skeleton).along([0.0, 0.1], q, zero, zero)
    expected = passive_moments(generic_model.joint_stops, q, zero)
    np.testing.assert_allclose(result.passive_torques, expected)
    assert result.passive_torques[0, ELBOW] == pytest.approx(15.0, rel=0.01)
    assert np.all(result.passive_torques[1] == 0.0)
    unstopped = Skeleton(dataclasses.replace(generic_model, joint_stops=()))
    without = InverseDynamics(unstopped).along([0.0, 0.1], q, zero, zero)
    assert np.all(without.passive_torques == 0.0)
    np.testing.assert_allclose(result.torques + result.passive_torques, without.torques,
                               atol=1e-12)


@pytest.fixture(scope="module")
def abduction(skeleton):
    return preset_motion("scapular-abduction", 5.0, 31, skeleton=skeleton)


@pytest.fixture(scope="module")
def paths(exported):
    return MusclePaths.from_file(exported["mjcf"])


def elbow_only_groups(model) -> list[str]:
    """Groups that do not cross the GH joint: they start on the humerus or distal to it."""
    return [g for g, m in model.muscles.items() if m.origin.body in ("humerus", "ulna", "radius")]


@pytest.mark.parametrize("load", [0.0, 2.0])
def test_extended_elbow_is_carried_by_its_stop(generic_model, skeleton, paths, abduction, load):
    """Scapular-plane abduction with the elbow extended, without reserves: every frame solves,
    the stop takes the elbow's flexion torque (the muscles' elbow moment plus the stop reaction
    is τ_ID) and the muscles that cross only the elbow stay below 50 N (measured: 6.8 N
    unloaded, 23.7 N with 2 kg, before issue 11's biceps elbow wrap)."""
    sharing = LoadSharing(generic_model, paths, skeleton, hand_load_kg=load)
    result = sharing.sls(abduction.time, abduction.q, abduction.qdot, abduction.qddot)
    assert set(result.status) == {"solved"}
    mech = sharing.mechanics(abduction.time, abduction.q, abduction.qdot, abduction.qddot)
    stop_moment = result.stop_reactions @ sharing.stop_directions.T
    muscles = np.einsum("nk,nk->n", mech.moment_arms[:, ELBOW], result.forces)
    np.testing.assert_allclose(muscles + stop_moment[:, ELBOW], mech.dynamics.torques[:, ELBOW],
                               atol=1e-6)
    assert np.all(stop_moment[:, ELBOW] >= 0.0)  # the extension stop pushes toward flexion
    # it carries the flexion torque the muscles leave: unloaded, on 28 of 31 frames (near the
    # hanging arm, frames 1-3, the biceps' 13.5 mm elbow arm at extension covers all of it)
    assert np.mean(stop_moment[:, ELBOW] > 0.0) > 0.85
    groups = list(result.groups)
    elbow_only = [groups.index(g) for g in elbow_only_groups(generic_model)]
    assert len(elbow_only) >= 6
    assert result.group_forces[:, elbow_only].max() < 50.0


@pytest.mark.parametrize("strength", ["constant", "force-length"])
def test_unloaded_abduction_recruits_no_elbow_muscle_above_50_n(generic_model, skeleton, paths,
                                                               strength):
    """The standard unloaded scapular abduction (151 frames, SLS, no reserves): every muscle
    crossing the elbow, the biceps and triceps long heads included, stays ≤ 50 N (issue 11;
    measured with strength constant 33.7 N biceps long, 37.6 N triceps long; before the biceps'
    elbow wrap, with about 0 mm elbow moment arm at extension, 91 and 58 N biceps long and
    short). With the strength at length (issue 25) the long triceps, also a shoulder muscle, is
    recruited at the shoulder beyond 90° (118.0 N at the most, 7 % of its F_max; the elbow stop
    takes its extension moment): it alone is bounded at 150 N, biceps long measured 36.5 N."""
    motion = preset_motion("scapular-abduction", samples=151, skeleton=skeleton)
    result = LoadSharing(generic_model, paths, skeleton, strength=strength).sls(
        motion.time, motion.q, motion.qdot, motion.qddot)
    assert set(result.status) == {"solved"}
    crossing = [g for g, m in generic_model.muscles.items()
                if m.insertion.body in ("ulna", "radius")]
    assert {"biceps_long", "biceps_short", "triceps_long", "brachialis"} <= set(crossing)
    forces = result.group_forces[:, [list(result.groups).index(g) for g in crossing]]
    bound = np.array([150.0 if g == "triceps_long" and strength == "force-length" else 50.0
                      for g in crossing])
    assert np.all(forces.max(axis=0) <= bound), dict(zip(crossing, forces.max(axis=0).round(1)))
