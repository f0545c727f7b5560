"""OpenSim export (issue 14): the .osim file's contents against the model, its scapulothoracic
gliders against the ribcage ellipsoids, and, where the `opensim` package is installed (opt-in:
pip install -e '.[opensim]'), OpenSim 4.6 itself against our Pinocchio and MuJoCo."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from shoulder_mj.export import MJCF_FILE, OSIM_FILE, export_model
from shoulder_mj.errors import SolverError
from shoulder_mj.export.osim import gliders, glider_coordinates
from shoulder_mj.kinematics.motion import DEPENDENT, INDEPENDENT, solve_dependent
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.rhythm import PRESETS, preset_motion

# Strings whose OpenSim path differs from MuJoCo's beyond 0.5 mm (length) or 1 mm (moment arm) at
# 7 samples of each standard motion: (length, moment-arm) bounds [m], measured + ~10 %. Why
# (assets/README.md, benchmarks/osim_paths.txt): supinator: MuJoCo keeps its sidesite wrap
# homotopic to origin -> sidesite -> via, OpenSim's quadrant is a fixed half-space, and where both
# wrap OpenSim's spiral path leaves its first tangent point 4.5 mm from MuJoCo's; serratus upper:
# OpenSim's computeMomentArm departs from -dL/dq of its own lengths by up to 1.2 mm (lengths
# 0.04 mm).
REACHED_GIRDLE_DEG = {  # the girdle ranges `ik --scale auto` reached on the 12 real trials of
    # Seth et al. 2019 (issue 27) [deg]
    "sc_axial_rotation": (0.7, 34.2), "sc_elevation": (-6.2, 46.4),
    "sc_protraction": (-23.3, 6.1), "ac_upward_rotation": (-20.4, 0.0)}
KNOWN_PATH_DIFFERENCES = {
    "serratus_anterior_upper_1": (0.1e-3, 1.4e-3),
    "supinator_1": (3.1e-3, 3.7e-3),
}


@pytest.fixture(scope="module")
def osim_files(generic_model, tmp_path_factory):
    """The MJCF and the .osim."""
    return export_model(generic_model, tmp_path_factory.mktemp("osim"), formats=("mjcf", "osim"))


def _girdle_postures(skeleton, box: np.ndarray, count: int, seed: int) -> np.ndarray:
    """Exact postures (Φ = 0, Newton continued from rest) at random points of a box of the four
    independent girdle coordinates [rad] (4, 2); the arm at rest."""
    girdle = [COORDINATES.index(c) for c in INDEPENDENT[:4]]
    rng = np.random.default_rng(seed)
    out = []
    for point in rng.uniform(box[:, 0], box[:, 1], (count, len(girdle))):
        q = solve_dependent(skeleton, np.zeros(len(COORDINATES)))
        try:
            for fraction in np.linspace(0.1, 1.0, 10):
                q[girdle] = fraction * point
                q = solve_dependent(skeleton, q)
        except SolverError:
            continue  # the scapula cannot reach the ribcage there
        out.append(q)
    return np.array(out)


def _glider_points(root: ET.Element, glider, angles: np.ndarray) -> np.ndarray:
    """The .osim glider joint's child origin [thorax frame, m] at (λ, φ) (n, 2): its parent
    offset plus its three translation expressions, read from the file."""
    joint = next(j for j in root.iter("CustomJoint") if j.get("name") == f"thorax_{glider.body}")
    offset = next(f for f in joint.iter("PhysicalOffsetFrame")
                  if f.get("name").endswith("_parent_offset"))
    assert np.allclose(np.array(offset.find("orientation").text.split(), dtype=float), 0)
    points = np.tile(np.array(offset.find("translation").text.split(), dtype=float),
                     (len(angles), 1))
    for axis in joint.iter("TransformAxis"):
        if axis.get("name").startswith("translation"):
            assert axis.find("coordinates").text.split() == list(glider.coordinates)
            function = axis.find("ExpressionBasedFunction")
            assert function.find("variables").text.split() == ["lon", "lat"]
            names = {"cos": np.cos, "sin": np.sin, "lon": angles[:, 0], "lat": angles[:, 1]}
            value = eval(function.find("expression").text, {"__builtins__": {}}, names)
            points += np.outer(value, np.array(axis.find("axis").text.split(), dtype=float))
    return points


def test_gliders_hold_ts_and_ai_on_their_ellipsoids(generic_model, osim_files, skeleton_of):
    """Issue 27, without OpenSim: each glider's joint (read from the .osim) keeps its body on the
    landmark's ribcage ellipsoid at any angles; its defaults and the PointConstraint put the
    landmark on it at rest; along the standard motions and over the girdle ranges our IK reaches
    on the real trials, glider_coordinates finds the landmark there, away from the poles."""
    root = ET.parse(osim_files[OSIM_FILE]).getroot()
    coordinates = {c.get("name"): c for c in root.iter("Coordinate")}
    constraints = {c.get("name"): c for c in root.iter("PointConstraint")}
    rng = np.random.default_rng(3)
    box = np.radians([REACHED_GIRDLE_DEG[c] for c in INDEPENDENT[:4]])
    postures = np.vstack([*(preset_motion(name, samples=7, skeleton=skeleton_of).q
                            for name in PRESETS), _girdle_postures(skeleton_of, box, 12, 7)])
    assert len(postures) >= 28  # 21 along the motions, 11 of 12 in the box
    values = glider_coordinates(generic_model, postures)
    for glider in gliders(generic_model):
        anywhere = np.column_stack([rng.uniform(-np.pi, np.pi, 50),
                                    rng.uniform(-1.5, 1.5, 50)])
        level = glider.ellipsoid.level(_glider_points(root, glider, anywhere))
        assert np.abs(level).max() < 1e-9
        rest = [float(coordinates[c].find("default_value").text) for c in glider.coordinates]
        landmark = generic_model.landmarks[glider.landmark]
        np.testing.assert_allclose(_glider_points(root, glider, np.array([rest]))[0], landmark,
                                   atol=1e-9)
        constraint = constraints[f"scapulothoracic_{glider.landmark}"]
        assert constraint.find("socket_body_2").text == f"/bodyset/{glider.body}"
        scapula = generic_model.frames["scapula"]
        np.testing.assert_allclose(scapula.origin + scapula.rotation @ np.array(
            constraint.find("location_body_1").text.split(), dtype=float), landmark, atol=1e-9)
        angles = np.column_stack([values[c] for c in glider.coordinates])
        points = np.array([skeleton_of.landmark_positions(q, [glider.landmark])[glider.landmark]
                           for q in postures])
        np.testing.assert_allclose(glider.point(angles), points, atol=1e-9)
        assert np.degrees(np.abs(angles[:, 1]).max()) < 60  # measured 27 (TS), 22 (AI)
    assert not list(root.iter("CoordinateCouplerConstraint"))


def test_osim_file_carries_the_model(generic_model, osim_files):
    root = ET.parse(osim_files[OSIM_FILE]).getroot()
    coordinates = {c.get("name"): c for c in root.iter("Coordinate")}
    assert list(coordinates) == [*COORDINATES, *(c for g in gliders(generic_model)
                                                 for c in g.coordinates)]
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
    free = {c.get("name") for c in root.iter("Coordinate")
            if c.findtext("is_free_to_satisfy_constraints") == "true"}
    assert free == {*DEPENDENT, *(c for g in gliders(generic_model) for c in g.coordinates)}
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


def test_opensim_keeps_the_scapula_on_the_ribcage(generic_model, osim_files, skeleton_of):
    """Issue 27 in OpenSim itself: the nine independent coordinates locked at exact postures over
    the girdle ranges our IK reaches on the real trials, OpenSim's assembly puts TS and AI on
    their ellipsoids and finds our dependent pair."""
    osim = pytest.importorskip("opensim")
    from shoulder_mj.export.opensim_check import assemble_on_ribcage

    model = osim.Model(str(osim_files[OSIM_FILE]))
    state = model.initSystem()
    box = np.radians([REACHED_GIRDLE_DEG[c] for c in INDEPENDENT[:4]])
    postures = _girdle_postures(skeleton_of, box, 12, 11)
    assert len(postures) >= 10  # measured 12
    dependent = [COORDINATES.index(c) for c in DEPENDENT]
    for q in postures:
        assembled, (ts, ai) = assemble_on_ribcage(model, state, q)
        # |Φ| (issue 27: ≤ 1e-3), measured ≤ 1e-9
        assert abs(generic_model.ribcage_ts.level(ts)) < 1e-6
        assert abs(generic_model.ribcage_ai.level(ai)) < 1e-6
        np.testing.assert_allclose(assembled[dependent], q[dependent], atol=1e-6)


def test_opensims_own_ik_keeps_the_scapula_on_the_ribcage(generic_model, osim_files,
                                                          skeleton_of, tmp_path):
    """OpenSim's InverseKinematicsTool on the .osim, noisy synthetic ISB markers of a scapular
    abduction 20 -> 120° (21 frames): the coordinates it writes meet our constraints."""
    osim = pytest.importorskip("opensim")
    from shoulder_mj.io.markers import write_trc
    from shoulder_mj.io.storage import read_storage
    from shoulder_mj.kinematics.synthetic_markers import synthetic_trial

    labels = ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL", "US", "RS")
    ones = dict.fromkeys(("thorax", "clavicle", "scapula", "humerus", "ulna", "radius"), 1.0)
    trial = synthetic_trial(generic_model, ones, labels, duration=0.2, seed=0, lab_frame=False)
    write_trc(tmp_path / "trial.trc", trial.markers, units="mm")
    model = osim.Model(str(osim_files[OSIM_FILE]))  # kept: the tool does not own it
    model.initSystem()
    tool = osim.InverseKinematicsTool()
    tool.setModel(model)
    tool.setResultsDir(str(tmp_path))  # its marker errors file, else in the working folder
    tool.setMarkerDataFileName(str(tmp_path / "trial.trc"))
    tool.setStartTime(float(trial.markers.time[0]))
    tool.setEndTime(float(trial.markers.time[-1]))
    tool.setOutputMotionFileName(str(tmp_path / "ik.mot"))
    for name in labels:
        task = osim.IKMarkerTask()
        task.setName(name)
        task.setWeight(1.0)
        tool.getIKTaskSet().cloneAndAppend(task)
    tool.run()
    storage = read_storage(tmp_path / "ik.mot")
    q = np.radians(np.column_stack([storage.column(c) for c in COORDINATES]))
    assert len(q) == len(trial.markers.time)
    # |Φ| (issue 27: ≤ 1e-3); measured 1.4e-5 over 150 frames (the tool's accuracy 1e-5)
    assert max(np.abs(skeleton_of.constraints(p)).max() for p in q) < 1e-4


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


def test_osim_markers_sit_at_the_subjects_marker_points(generic_model):
    """A subject's skin-marker point (``marker_offsets``, [marker_points]) is where the .osim
    puts that marker; the other markers stay at their landmarks."""
    from dataclasses import replace

    from shoulder_mj.export.osim import osim_string

    offset = np.array([0.009, -0.003, 0.005])
    model = replace(generic_model, marker_offsets={"AA": offset})
    root = ET.fromstring(osim_string(model, model.string_counts(1)))
    frames = model.frames
    for marker in root.iter("Marker"):
        code = marker.get("name")
        local = frames[model.landmark_bodies[code]].to_local(model.landmarks[code])
        expected = local + (offset if code == "AA" else 0.0)
        np.testing.assert_allclose(np.array(marker.find("location").text.split(), dtype=float),
                                   expected, atol=1e-12)
