"""OpenSim export (issue 14): the .osim file's contents against the model, the coupling
polynomials against the constraints, and, where the `opensim` package is installed (opt-in:
pip install -e '.[opensim]'), OpenSim 4.6 itself against our Pinocchio and MuJoCo."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shoulder_mj.export import MJCF_FILE, OSIM_FILE, export_model
from shoulder_mj.errors import SolverError
from shoulder_mj.export.osim import (REACHED_GIRDLE_DEG, coupling_fit, osim_string,
                                     polynomial_terms)
from shoulder_mj.kinematics.motion import DEPENDENT, solve_dependent
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.rhythm import PRESETS, preset_motion

# Strings whose OpenSim path differs from MuJoCo's beyond 0.5 mm (length) or 1 mm (moment arm) at
# 7 samples of each standard motion: (length, moment-arm) bounds [m], measured + ~10 %. Why
# (assets/README.md, benchmarks/osim_paths.txt): supinator: MuJoCo keeps its sidesite wrap
# homotopic to origin -> sidesite -> via, OpenSim's quadrant is a fixed half-space, and where both
# wrap OpenSim's spiral path leaves its first tangent point 4.5 mm from MuJoCo's; serratus upper:
# OpenSim's computeMomentArm departs from -dL/dq of its own lengths by up to 1.2 mm (lengths
# 0.04 mm).
KNOWN_PATH_DIFFERENCES = {
    "serratus_anterior_upper_1": (0.1e-3, 1.4e-3),
    "supinator_1": (3.1e-3, 3.7e-3),
}


@pytest.fixture(scope="module")
def fit(generic_model):
    return coupling_fit(generic_model)


@pytest.fixture(scope="module")
def osim_files(generic_model, fit, tmp_path_factory):
    """The MJCF and the .osim (written with the module's fit: one fit per module)."""
    folder = tmp_path_factory.mktemp("osim")
    files = export_model(generic_model, folder, formats=("mjcf",))
    files[OSIM_FILE] = folder / OSIM_FILE
    files[OSIM_FILE].write_text(osim_string(generic_model, generic_model.string_counts(), fit))
    return files


def test_polynomial_terms_follow_opensims_order():
    """OpenSim 4.6 MultivariatePolynomialFunction(dimension 3, order 2).getTermValues([2, 3, 5])
    returned [1, 5, 25, 3, 15, 9, 2, 10, 6, 4]."""
    np.testing.assert_array_equal(polynomial_terms(np.array([[2.0, 3.0, 5.0]]), 2)[0],
                                  [1, 5, 25, 3, 15, 9, 2, 10, 6, 4])


def test_coupling_keeps_the_scapula_on_the_ribcage(fit, skeleton_of):
    assert fit.dependent == DEPENDENT
    assert fit.max_level_motions < 1.5e-3  # |Φ| (dimensionless), measured 9.9e-4 (order 10)
    assert fit.max_level_workspace < 8e-3  # measured 7.3e-3 at the workspace's edges
    motion = preset_motion("sagittal-flexion", samples=11, skeleton=skeleton_of)
    girdle = [COORDINATES.index(c) for c in fit.independent]
    dependent = [COORDINATES.index(c) for c in fit.dependent]
    fitted = polynomial_terms(motion.q[:, girdle], fit.order) @ fit.coefficients.T
    assert np.degrees(np.abs(fitted - motion.q[:, dependent]).max()) < 1.0


def test_coupling_holds_over_the_ranges_real_trials_reach(generic_model, fit, skeleton_of):
    """Issue 27: exact postures (Φ = 0) at random points of REACHED_GIRDLE_DEG, the girdle ranges
    our IK reaches on the 12 real trials, none of them fitted: the couplers' |Φ| there."""
    girdle = [COORDINATES.index(c) for c in fit.independent]
    dependent = [COORDINATES.index(c) for c in fit.dependent]
    box = np.radians([REACHED_GIRDLE_DEG[c] for c in fit.independent])
    rest = np.zeros(len(COORDINATES))
    rng = np.random.default_rng(7)
    levels = []
    for point in rng.uniform(box[:, 0], box[:, 1], (40, len(girdle))):
        q = solve_dependent(skeleton_of, rest)
        try:
            for fraction in np.linspace(0.1, 1.0, 10):
                q[girdle] = fraction * point
                q = solve_dependent(skeleton_of, q)
        except SolverError:
            continue  # the scapula cannot reach the ribcage there
        q[dependent] = polynomial_terms(q[girdle][None], fit.order)[0] @ fit.coefficients.T
        levels.append(np.abs(skeleton_of.constraints(q)).max())
    assert len(levels) >= 20
    # measured 1.9e-3 over 36 postures: the 1e-3 is not met at the box's far corners
    # (benchmarks/osim_scapulothoracic.txt: 0.5e-3 to 1.8e-3 at the trials' own IK postures)
    assert max(levels) < 2.5e-3, max(levels)


def test_osim_file_carries_the_model(generic_model, osim_files):
    root = ET.parse(osim_files[OSIM_FILE]).getroot()
    coordinates = {c.get("name"): c for c in root.iter("Coordinate")}
    assert list(coordinates) == list(COORDINATES)
    for c in generic_model.coordinates:
        low, high = map(float, coordinates[c.name].find("range").text.split())
        assert (low, high) == pytest.approx(c.range, abs=1e-9)
    assert sorted(m.get("name") for m in root.iter("Marker")) == sorted(generic_model.landmarks)
    muscles = list(root.iter("DeGrooteFregly2016Muscle"))
    counts = generic_model.string_counts()
    assert len(muscles) == sum(counts.values())
    for muscle in muscles:
        group = generic_model.muscles[muscle.get("name").rsplit("_", 1)[0]]
        assert float(muscle.find("max_isometric_force").text) == pytest.approx(
            group.max_isometric_force / counts[group.name], rel=1e-9)
        assert float(muscle.find("optimal_fiber_length").text) == pytest.approx(
            group.optimal_fiber_length, rel=1e-9)
        assert float(muscle.find("tendon_slack_length").text) == pytest.approx(
            group.tendon_slack_length, rel=1e-9)
    masses = {b.get("name"): float(b.find("mass").text) for b in root.iter("Body")}
    for name, segment in generic_model.segments.items():
        assert masses[name] == pytest.approx(segment.mass, rel=1e-9)
    assert {c.find("dependent_coordinate_name").text
            for c in root.iter("CoordinateCouplerConstraint")} == set(DEPENDENT)
    limits = {f.find("coordinate").text: f for f in root.iter("CoordinateLimitForce")}
    assert sorted(limits) == sorted(s.coordinate for s in generic_model.joint_stops)


def test_opensim_limit_forces_are_our_joint_stops(generic_model, osim_files):
    """OpenSim's CoordinateLimitForce from the export = shoulder_mj.model.passive's moment."""
    osim = pytest.importorskip("opensim")
    model = osim.Model(str(osim_files[OSIM_FILE]))
    state = model.initSystem()
    for stop in generic_model.joint_stops:
        force = osim.CoordinateLimitForce.safeDownCast(
            model.getForceSet().get(f"{stop.coordinate}_stops"))
        coordinate = model.getCoordinateSet().get(stop.coordinate)
        for q in (stop.lower - 0.05, stop.lower - 0.01, 0.5 * (stop.lower + stop.upper),
                  stop.upper + 0.02):
            coordinate.setValue(state, q, False)
            coordinate.setSpeedValue(state, 0.0)
            model.realizeDynamics(state)
            assert force.calcLimitForce(state) == pytest.approx(stop.moment(q, 0.0), abs=1e-9)


def test_opensim_reproduces_our_kinematics_paths_and_gravity(generic_model, osim_files,
                                                              skeleton_of):
    pytest.importorskip("opensim")
    from shoulder_mj.export.opensim_check import compare_with_opensim

    postures = np.vstack([preset_motion(name, samples=7, skeleton=skeleton_of).q
                          for name in PRESETS])
    agreement = compare_with_opensim(generic_model, osim_files[OSIM_FILE],
                                     osim_files[MJCF_FILE], postures)
    assert agreement.marker < 1e-4  # [m]
    assert agreement.gravity_torque < 1e-6  # [N m]
    beyond = agreement.beyond(0.5e-3, 1e-3)
    assert set(beyond) <= set(KNOWN_PATH_DIFFERENCES), beyond
    for name, (length, arm) in beyond.items():
        assert length <= KNOWN_PATH_DIFFERENCES[name][0] and arm <= KNOWN_PATH_DIFFERENCES[name][1]


@pytest.fixture(scope="module")
def skeleton_of(generic_model):
    from shoulder_mj.model.skeleton import Skeleton

    return Skeleton(generic_model)


def test_export_format_option(tmp_path, capsys):
    from shoulder_mj.cli.main import main

    assert main(["export", "--out", str(tmp_path / "u"), "--format", "urdf"]) == 0
    # the URDF's <visual> bone meshes come with it (issue 13), and the run's manifest
    assert sorted(p.name for p in (tmp_path / "u").iterdir()) == [
        "meshes", "shoulder_elbow.urdf", "shoulder_mj_run.json"]
    assert main(["export", "--out", str(tmp_path / "x"), "--format", "urdf,sdf"]) == 2
    assert "unknown export format(s) sdf; known: urdf, mjcf, osim" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def _osim_rest_points(root: ET.Element, generic_model, muscle: str) -> np.ndarray:
    """A muscle's .osim path points at the reference posture, thorax frame [m]."""
    element = next(m for m in root.iter("DeGrooteFregly2016Muscle") if m.get("name") == muscle)
    points = []
    for point in element.iter("PathPoint"):
        frame = generic_model.frames[point.find("socket_parent_frame").text.rsplit("/", 1)[1]]
        points.append(frame.origin + frame.rotation @ np.array(
            point.find("location").text.split(), dtype=float))
    return np.array(points)


def test_osim_paths_are_the_mjcf_paths(generic_model, osim_files, mj_model):
    """The path agreement without OpenSim (issue 27): each MJCF wrap is an .osim wrap over the same
    obstacle, its quadrant the sidesite's half-space where the sidesite changes MuJoCo's path; a
    sidesite inside its obstacle, with obstacle and neighbours on one body, is a path point at
    MuJoCo's contact point, so the .osim's straight path equals MuJoCo's length at rest."""
    root = ET.parse(osim_files[OSIM_FILE]).getroot()
    wraps = {w.get("name"): w for tag in ("WrapCylinder", "WrapSphere") for w in root.iter(tag)}
    data = mujoco.MjData(mj_model)
    mujoco.mj_forward(mj_model, data)
    contact_strings = 0
    for muscle in root.iter("DeGrooteFregly2016Muscle"):
        name = muscle.get("name")
        group = generic_model.muscles[name.rsplit("_", 1)[0]]
        mjcf_wraps = [i for i in group.path if i.kind == "wrap"]
        osim_wraps = [wraps[w.find("wrap_object").text] for w in muscle.iter("PathWrap")]
        contacts = [p for p in muscle.iter("PathPoint") if "_contact" in p.get("name")]
        assert len(osim_wraps) + len(contacts) == len(mjcf_wraps), name
        inside = [i for i in mjcf_wraps if i.sidesite is not None and np.linalg.norm(
            i.sidesite - generic_model.obstacles[i.obstacle].center)
            < generic_model.obstacles[i.obstacle].radius]
        assert len(contacts) == len(inside), name
        for item, wrap in zip([i for i in mjcf_wraps if i not in inside], osim_wraps):
            obstacle = generic_model.obstacles[item.obstacle]
            assert float(wrap.find("radius").text) == pytest.approx(obstacle.radius, rel=1e-9)
            frame = generic_model.frames[obstacle.body]
            centre = frame.origin + frame.rotation @ np.array(
                wrap.find("translation").text.split(), dtype=float)
            np.testing.assert_allclose(centre, obstacle.center, atol=1e-9)
            if wrap.find("quadrant").text == "+x":
                x = frame.rotation @ Rotation.from_euler("XYZ", np.array(
                    wrap.find("xyz_body_rotation").text.split(), dtype=float)).as_matrix()[:, 0]
                side = item.sidesite - obstacle.center
                if obstacle.axis is not None:
                    axis = obstacle.axis / np.linalg.norm(obstacle.axis)
                    side = side - axis * (side @ axis)
                np.testing.assert_allclose(x, side / np.linalg.norm(side), atol=1e-9)
        if contacts and not osim_wraps:
            contact_strings += 1
            points = _osim_rest_points(root, generic_model, name)
            length = np.linalg.norm(np.diff(points, axis=0), axis=1).sum()
            assert length == pytest.approx(data.ten_length[mj_model.tendon(name).id], abs=1e-9)
    assert contact_strings >= 2  # the wrist tori of ECRB and ECU
