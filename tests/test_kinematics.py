"""Feasible motion generation (SPEC §4): quintics against their closed form, J̇q̇ against finite
differences of Φ, velocities and accelerations against finite differences in time, .mot files."""

from __future__ import annotations

import numpy as np
import pytest

from shoulder_mj.errors import InputFileError, InvalidParameterError, SolverError
from shoulder_mj.kinematics.motion import (DEPENDENT, INDEPENDENT, Motion, constraint_bias,
                                           generate_motion, project_derivatives, quintic,
                                           read_motion, smooth_motion, solve_dependent,
                                           write_motion)
from shoulder_mj.names import COORDINATES
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.io.storage import Storage, read_storage, write_storage

DEP = [COORDINATES.index(c) for c in DEPENDENT]
IND = [COORDINATES.index(c) for c in INDEPENDENT]
START = {"sc_elevation": 0.05, "gh_plane_of_elevation": 0.4, "gh_elevation": 0.3}
END = {"sc_elevation": 0.2, "sc_protraction": -0.1, "ac_upward_rotation": 0.15,
       "gh_plane_of_elevation": 0.7, "gh_elevation": 1.2, "gh_axial_rotation": 0.3,
       "elbow_flexion": 1.0, "forearm_pronation": -0.5}


@pytest.fixture(scope="module")
def skeleton(generic_model):
    return Skeleton(generic_model)


@pytest.fixture(scope="module")
def motion(skeleton):
    return generate_motion(skeleton, START, END, 1.0, 401,
                           final_velocity={"gh_elevation": 0.5})


def test_rest_to_rest_quintic_is_the_minimum_jerk_polynomial():
    t = np.linspace(0.0, 2.0, 9)
    value, velocity, acceleration = quintic(t, 2.0, [1.0], [3.0], [0.0], [0.0], [0.0], [0.0])
    s = t / 2.0
    np.testing.assert_allclose(value[:, 0], 1 + 2 * (10 * s**3 - 15 * s**4 + 6 * s**5))
    np.testing.assert_allclose(velocity[:, 0], 2 * (30 * s**2 - 60 * s**3 + 30 * s**4) / 2.0,
                               atol=1e-12)
    np.testing.assert_allclose(acceleration[:, 0], 2 * (60 * s - 180 * s**2 + 120 * s**3) / 4.0,
                               atol=1e-12)


def test_quintic_meets_general_end_conditions():
    value, velocity, acceleration = quintic(np.array([0.0, 1.5]), 1.5, [0.1, -1], [2, 0.5],
                                            [0.3, 0], [-1, 0.2], [4, 0], [0, -3])
    np.testing.assert_allclose(value, [[0.1, -1], [2, 0.5]], atol=1e-12)
    np.testing.assert_allclose(velocity, [[0.3, 0], [-1, 0.2]], atol=1e-12)
    np.testing.assert_allclose(acceleration, [[4, 0], [0, -3]], atol=1e-11)


@pytest.mark.parametrize("seed", range(3))
def test_constraint_bias_is_the_second_derivative_of_phi(skeleton, seed):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-0.4, 0.4, 11)
    v = rng.uniform(-2.0, 2.0, 11)
    h = 1e-4
    numeric = (skeleton.constraints(q + h * v) - 2 * skeleton.constraints(q)
               + skeleton.constraints(q - h * v)) / h**2
    np.testing.assert_allclose(constraint_bias(skeleton, q, v), numeric, rtol=1e-5, atol=1e-5)


def test_solve_dependent_puts_ts_and_ai_on_the_ribcage(skeleton):
    q = np.zeros(11)
    q[IND[:4]] = [0.1, 0.15, -0.1, 0.1]
    solved = solve_dependent(skeleton, q)
    np.testing.assert_allclose(skeleton.constraints(solved), 0.0, atol=1e-12)
    np.testing.assert_array_equal(solved[IND], q[IND])
    assert np.all(np.abs(solved[DEP]) > 1e-3)


def test_unreachable_girdle_is_a_solver_error_naming_the_sample(skeleton):
    q = np.zeros(11)
    q[COORDINATES.index("ac_upward_rotation")] = 1.2  # 69°: AI lifts off any ribcage fit
    with pytest.raises(SolverError, match="sample 7.*ac_upward_rotation = 68.75°"):
        solve_dependent(skeleton, q, where="sample 7")


def test_generated_motion_is_feasible_and_follows_the_quintics(skeleton, motion):
    assert max(np.abs(skeleton.constraints(q)).max() for q in motion.q) < 1e-11
    for name in ("gh_elevation", "elbow_flexion"):
        np.testing.assert_allclose(motion.coordinate(name)[[0, -1]],
                                   [START.get(name, 0.0), END[name]], atol=1e-12)
    np.testing.assert_allclose(motion.qdot[-1, COORDINATES.index("gh_elevation")], 0.5)
    untouched = COORDINATES.index("sc_axial_rotation")
    assert np.all(motion.q[:, untouched] == 0.0)


def test_velocities_and_accelerations_match_finite_differences_in_time(motion):
    dt = motion.time[1] - motion.time[0]
    inner = slice(1, -1)
    fd_velocity = (motion.q[2:] - motion.q[:-2]) / (2 * dt)
    fd_acceleration = (motion.q[2:] - 2 * motion.q[1:-1] + motion.q[:-2]) / dt**2
    scale = np.abs(motion.qdot).max()
    np.testing.assert_allclose(motion.qdot[inner], fd_velocity, atol=1e-4 * scale)
    np.testing.assert_allclose(motion.qddot[inner], fd_acceleration,
                               atol=1e-3 * np.abs(motion.qddot).max())
    assert np.abs(motion.qdot[:, DEP]).max() > 0.05  # the dependent ones do move


def test_projection_recovers_consistent_velocities(skeleton, motion):
    rng = np.random.default_rng(4)
    i = np.arange(0, motion.time.size, 40)
    q, qdot, qddot = motion.q[i], motion.qdot[i], motion.qddot[i]
    jac = [skeleton.constraint_jacobian(x) for x in q]
    noisy_qdot = qdot + np.array([j.T @ rng.normal(size=2) for j in jac])
    noisy_qddot = qddot + np.array([j.T @ rng.normal(size=2) for j in jac])
    fixed_qdot, fixed_qddot = project_derivatives(skeleton, q, noisy_qdot, noisy_qddot)
    np.testing.assert_allclose(fixed_qdot, qdot, atol=1e-10)
    np.testing.assert_allclose(fixed_qddot, qddot, atol=1e-9)


@pytest.mark.parametrize("bad, match", [
    ({"ac_tilt": 0.1}, "solved from the scapulothoracic constraints"),
    ({"gh_elevaton": 0.1}, "unknown coordinate 'gh_elevaton'"),
    ({"gh_elevation": 4.0}, r"gh_elevation = 229.18° .* outside its range"),
])
def test_bad_prescriptions_are_named(skeleton, bad, match):
    with pytest.raises(InvalidParameterError, match=match):
        generate_motion(skeleton, {}, bad, 1.0, 5)


def test_motion_file_round_trip_is_exact(tmp_path, motion):
    path = tmp_path / "m.mot"
    write_motion(path, motion)
    back = read_motion(path)
    assert read_storage(path).in_degrees is False
    for name in ("time", "q", "qdot", "qddot"):
        np.testing.assert_array_equal(getattr(back, name), getattr(motion, name))


def test_motion_in_degrees_is_converted(tmp_path, motion):
    columns = read_storage(_written(tmp_path, motion)).columns
    data = np.column_stack([motion.time, np.degrees(motion.q), np.degrees(motion.qdot),
                            np.degrees(motion.qddot)])
    path = tmp_path / "deg.mot"
    write_storage(path, Storage(columns, data, True, "in degrees"))
    np.testing.assert_allclose(read_motion(path).qdot, motion.qdot, rtol=1e-14, atol=1e-15)


def test_a_coordinate_only_opensim_mot_gets_its_derivatives(tmp_path, skeleton, motion):
    """OpenSim IK writes coordinates only, in degrees, with free-text header lines."""
    rows = motion.time.size // 4 + 1  # 100 Hz
    data = np.column_stack([motion.time, np.degrees(motion.q)])[::4]
    header = ["Coordinates", "version=1", f"nRows={rows}", f"nColumns={1 + len(COORDINATES)}",
              "inDegrees=yes", "", "Units are S.I. units (second, meters, Newtons, ...)",
              "Angles are in degrees.", "", "endheader", "\t".join(("time", *COORDINATES))]
    path = tmp_path / "opensim_ik.mot"
    path.write_text("\n".join(header + ["\t".join(f"{v:.8f}" for v in row) for row in data])
                    + "\n")
    read = read_motion(path, skeleton, cutoff=6.0)  # smooth_motion, as `ik --smooth 6`
    inner = slice(10, -10)  # the ends of a zero-phase filter see the padding
    np.testing.assert_allclose(read.q, motion.q[::4], atol=2e-3)
    # q̇, q̈ from q at 4 Hz (DERIVATIVE_CUTOFF): the 1 s quintic ends moving; measured q̇ 0.029
    # rad/s off (0.009 from the 6 Hz q), q̈ 7.7 % of its peak (8.8 %)
    np.testing.assert_allclose(read.qdot[inner], motion.qdot[::4][inner], atol=0.04)
    assert np.abs(read.qddot[inner] - motion.qddot[::4][inner]).max() \
        < 0.12 * np.abs(motion.qddot).max()
    assert max(np.abs(skeleton.constraints(q)).max() for q in read.q) < 1e-11
    exact = read_motion(path, skeleton, cutoff=0.0)  # no smoothing: q as written
    np.testing.assert_allclose(exact.q, np.radians(np.round(np.degrees(motion.q[::4]), 8)),
                               atol=1e-12)


def test_smoothed_derivatives_come_from_the_lower_cutoff(skeleton):
    """smooth_motion: q at its cut-off (6 Hz), q̇ and q̈ from q at DERIVATIVE_CUTOFF (4 Hz),
    consistent with the constraints at the smoothed q; on a 2 s motion with 0.05° of white
    noise on q (about the marker noise floor of the Seth 2019 trials) the accelerations are
    closer to the truth than those of the 6 Hz q (measured RMS error 0.053 against 0.162
    rad/s², the motion's own RMS 0.51)."""
    truth = generate_motion(skeleton, START, END, 2.0, 201)
    noisy = truth.q + np.radians(0.05) * np.random.default_rng(0).standard_normal(truth.q.shape)
    split = smooth_motion(skeleton, truth.time, noisy)
    same = smooth_motion(skeleton, truth.time, noisy, 6.0, 6.0)
    np.testing.assert_array_equal(split.q, same.q)
    inner = slice(20, -20)  # the filter's ends see its padding
    error = [np.sqrt(np.mean((m.qddot[inner] - truth.qddot[inner]) ** 2)) for m in (split, same)]
    assert error[0] < 0.5 * error[1]
    for q, qdot in zip(split.q[::20], split.qdot[::20]):
        assert np.abs(skeleton.constraint_jacobian(q) @ qdot).max() < 1e-10
    low = smooth_motion(skeleton, truth.time, truth.q, 3.0)  # a q cut-off below 4 Hz: its own
    np.testing.assert_array_equal(low.qddot,
                                  smooth_motion(skeleton, truth.time, truth.q, 3.0, 3.0).qddot)
    with pytest.raises(InvalidParameterError, match="derivative cut-off"):
        smooth_motion(skeleton, truth.time, truth.q, 6.0, -1.0)


@pytest.mark.parametrize("in_degrees", [False, True])
def test_a_coordinate_only_file_gets_its_derivatives(tmp_path, motion, in_degrees):
    """An OpenSim-style .mot with q only (degrees or radians): q̇ and q̈ from the cubic spline
    through q agree with the exact ones to the spline's error (401 samples)."""
    path = tmp_path / "q_only.mot"
    q = np.degrees(motion.q) if in_degrees else motion.q
    write_storage(path, Storage(("time", *COORDINATES), np.column_stack([motion.time, q]),
                                in_degrees, "q only"))
    back = read_motion(path)
    np.testing.assert_allclose(back.q, motion.q, atol=1e-12)
    scale = np.abs(motion.qdot).max()
    assert np.abs(back.qdot - motion.qdot).max() < 1e-3 * scale
    inner = slice(5, -5)  # not-a-knot ends are less accurate
    assert np.abs(back.qddot[inner] - motion.qddot[inner]).max() < 1e-2 * np.abs(
        motion.qddot).max()


def test_a_file_with_some_speeds_is_rejected(tmp_path, motion):
    path = tmp_path / "partial.mot"
    write_storage(path, Storage(("time", *COORDINATES, "sc_axial_rotation_speed"), np.column_stack(
        [motion.time, motion.q, motion.qdot[:, 0]]), False, "some speeds"))
    with pytest.raises(InputFileError, match="has sc_axial_rotation_speed but not"):
        read_motion(path)


def test_motion_validates_shapes():
    with pytest.raises(InvalidParameterError, match="qdot has shape"):
        Motion(np.arange(3.0), np.zeros((3, 11)), np.zeros((2, 11)), np.zeros((3, 11)))


def _written(tmp_path, motion) -> str:
    path = tmp_path / "written.mot"
    write_motion(path, motion)
    return path
