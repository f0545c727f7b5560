"""The shipped model files on their own (issue 13): every file loads in each tool that installs
from PyPI (MuJoCo, Pinocchio, yourdfpy, pybullet, check_urdf from cmeel-urdfdom); the MJCFs
simulate in plain MuJoCo (zero controls, then 10 s of random controls); the passive joint stops
are soft joint limits that hold the moment of model.passive (issue 11); the MuJoCo muscles
give F_max at optimal length; the package's own uses are unaffected; an offscreen picture."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from shoulder_mj.envs.held_controls import held_random_controls
from shoulder_mj.forward.forward_dynamics import package_dynamics
from shoulder_mj.model.files import model_files
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.names import COORDINATES

FILES = model_files()
MJCFS = ("mjcf", "mjcf_gh6", "mjcf_muscles")
STOP_JOINTS = ("elbow_flexion", "forearm_pronation")  # the model's passive stops
MODEL_MASS = 4.3605  # [kg] clavicle + scapula + humerus + ulna + radius (Table 2.1, male)
ROOT = Path(__file__).resolve().parents[1]


def surface_distances(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """Signed distance [m] of TS and AI from their ribcage ellipsoid geoms (the ellipsoid's
    level Φ scaled by its smallest semi-axis / 2: first order in the distance)."""
    out = []
    for label in ("TS", "AI"):
        g = m.geom(f"thorax_ellipsoid_{label}").id
        local = d.geom_xmat[g].reshape(3, 3).T @ (d.site_xpos[m.site(f"landmark_{label}").id]
                                                  - d.geom_xpos[g])
        level = np.sum((local / m.geom_size[g]) ** 2) - 1.0
        out.append(level * m.geom_size[g].min() / 2)
    return np.array(out)


def test_model_files_are_shipped():
    assert set(FILES) == {"urdf", "mjcf", "mjcf_gh6", "mjcf_muscles", "scene", "meshes"}
    assert all(p.exists() for p in FILES.values())
    assert (FILES["meshes"] / "LICENSE-APACHE-2.0").exists()
    assert (FILES["meshes"] / "NOTICE").exists()
    assert (ROOT / "LICENSE").read_text().startswith("BSD 3-Clause License")


@pytest.mark.parametrize("key", MJCFS + ("scene",))
def test_mjcf_loads_with_meshes_and_constraints(key):
    m = mujoco.MjModel.from_xml_path(str(FILES[key]))
    assert m.nmesh == 6 and m.neq == 2
    assert {m.eq(i).name for i in range(m.neq)} == {"scapulothoracic_TS", "scapulothoracic_AI"}
    assert np.isclose(m.body_mass.sum(), MODEL_MASS, rtol=1e-9)


@pytest.mark.parametrize("key", MJCFS)
def test_mjcf_simulates_natively(key):
    """Plain MuJoCo, the file's timestep: 1 s of zero controls (the girdle settles on the
    ribcage), then 10 s of new uniform random controls in [0, ctrlrange] every step."""
    m = mujoco.MjModel.from_xml_path(str(FILES[key]))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("rest").id)
    mujoco.mj_forward(m, d)
    assert np.abs(surface_distances(m, d)).max() < 1e-9
    for _ in range(round(1.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    settled = surface_distances(m, d)
    # 1.5 mm: the MuJoCo-muscle file is not at rest after 1 s (its passive fibre forces swing the
    # arm, joint speeds 2.5-2.9 rad/s at 3 s): TS measured 0.87/1.13/0.66 mm off at 1/2/3 s
    # before issue 11's muscle attachments, 1.30/0.78/0.70 mm after; the tension files 0.09 mm
    assert np.abs(settled).max() < 1.5e-3, f"zero controls: TS, AI off the ribcage by {settled} m"
    rng = np.random.default_rng(0)
    low, high = m.actuator_ctrlrange.T
    worst, slides = 0.0, 0.0
    slide_qpos = [m.joint(n).qposadr[0] for n in ("gh_tx", "gh_ty", "gh_tz")] \
        if key == "mjcf_gh6" else []
    stops = [m.joint(n) for n in STOP_JOINTS]
    stop_qpos = [j.qposadr[0] for j in stops]
    stop_range = np.array([m.jnt_range[j.id] for j in stops])
    past = np.zeros((len(stops), 2))  # [rad] furthest beyond each joint's lower, upper stop
    for k in range(round(10.0 / m.opt.timestep)):
        d.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(m, d)
        if slide_qpos:
            slides = max(slides, np.abs(d.qpos[slide_qpos]).max())
        q = d.qpos[stop_qpos]
        past = np.maximum(past, np.column_stack([stop_range[:, 0] - q, q - stop_range[:, 1]]))
        if k % 20 == 0:
            worst = max(worst, np.abs(surface_distances(m, d)).max())
    assert all(w.number == 0 for w in d.warning), f"MuJoCo warnings {d.warning}"
    assert d.time > 10.9 and np.all(np.isfinite(d.qpos))
    past_deg = np.degrees(past.max(axis=1))
    print(f"{key}: settled {settled} m, random controls |d| ≤ {worst} m, slides ≤ {slides} m, "
          f"past the stops {dict(zip(STOP_JOINTS, past_deg.round(2).tolist()))} deg")
    bound = 0.015 if key == "mjcf_gh6" else 0.01  # measured 0.5 mm (gh6), 0.6 mm, 0.7 mm
    assert worst < bound, f"random controls: TS/AI up to {worst} m off the ribcage"
    assert slides < 0.025, f"the humeral head left the glenoid by {slides} m"
    # the stops hold: measured 4.3, 4.5, 1.9 deg past the elbow's (21 N m of the stop's
    # spring at 4.3 deg), 0, 0, 0 past the forearm's (mjcf, gh6, muscles); with MuJoCo's
    # default limits at the coordinate ranges before, 19.4 and 24.6 deg
    assert past_deg[0] < 15.0 and past_deg[1] < 12.0, f"past the stops by {past_deg} deg"


HELD_HOLDS = (0.001, 0.02, 0.1)  # [s] the benchmark's 1 and 100 ms and one between


@pytest.mark.parametrize("key", MJCFS)
@pytest.mark.parametrize("hold", HELD_HOLDS)
def test_mjcf_holds_under_held_random_controls(key, hold):
    """The benchmark's check, short (issue 27): 3 s of random controls held `hold`, no MuJoCo
    warning, TS and AI within |Φ| 0.05 of the ribcage, the GH head (six-DOF file) within 1 mm
    of its slide limits (their brakes, shoulder_mj.model.mjcf; without them 4-8 mm), the elbow
    and forearm within 15 deg of their stops (benchmarks/mjcf_held_controls.py runs more)."""
    m = mujoco.MjModel.from_xml_path(str(FILES[key]))
    run = held_random_controls(m, hold, seed=0, duration=3.0)
    assert run.failure is None, f"{key} hold {hold} s: {run.failure} at {run.time} s"
    assert run.time == pytest.approx(3.0)


def test_tension_falls_with_shortening_speed():
    """The tension files' actuators (issue 27): tension ctrl (1 - v / v_max) within [0, F_max],
    v the string's shortening speed, v_max the speed at which the MuJoCo-muscle file's force
    vanishes (vmax L0); exactly ctrl at rest and, at every speed, in the package's dynamics."""
    muscles = mujoco.MjModel.from_xml_path(str(FILES["mjcf_muscles"]))
    optimal = (np.diff(muscles.actuator_lengthrange, axis=1).ravel()
               / np.diff(muscles.actuator_gainprm[:, :2], axis=1).ravel())
    v_max = dict(zip((muscles.actuator(i).name for i in range(muscles.nu)),
                     muscles.actuator_gainprm[:, 6] * optimal))
    for key in ("mjcf", "mjcf_gh6"):
        m = mujoco.MjModel.from_xml_path(str(FILES[key]))
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, m.key("rest").id)
        d.ctrl[:] = m.actuator_ctrlrange[:, 1] * np.random.default_rng(1).uniform(size=m.nu)
        mujoco.mj_forward(m, d)
        np.testing.assert_allclose(d.actuator_force, d.ctrl, rtol=1e-12)
        d.qvel[:] = np.random.default_rng(2).normal(0.0, 50.0, m.nv)
        mujoco.mj_forward(m, d)
        shortening = d.actuator_velocity  # gear -1: -dL/dt
        limit = np.array([v_max[m.actuator(i).name] for i in range(m.nu)])
        assert np.any(shortening > limit) and np.any(shortening < -0.1 * limit)
        expected = np.clip(d.ctrl * (1.0 - shortening / limit), 0.0, m.actuator_ctrlrange[:, 1])
        # 1e-7: both files' numbers are written to 10 digits (v_max from the muscle file's three)
        np.testing.assert_allclose(d.actuator_force, expected, rtol=1e-7, atol=1e-9)
        mujoco.mj_forward(package_dynamics(m), d)
        np.testing.assert_allclose(d.actuator_force, d.ctrl, rtol=1e-12)


STOP_REST_CASES = [("elbow_flexion", "lower", 1.0), ("elbow_flexion", "lower", 3.0),
                   ("elbow_flexion", "lower", 5.0), ("elbow_flexion", "upper", 3.0),
                   ("forearm_pronation", "lower", 1.0), ("forearm_pronation", "lower", 5.0),
                   ("forearm_pronation", "upper", 5.0)]


@pytest.mark.parametrize("key", ("mjcf", "mjcf_gh6"))
def test_stops_rest_where_passive_predicts(key, generic_model):
    """Plain MuJoCo, zero tensions, gravity off, every other joint's damping raised in memory
    only so that the arm comes to rest (the tested joint's own stays 0: under the six-DOF file's
    `discrete` integrator a limit's impedance is set against its row's effective inertia
    M + h D, so its statics depend on that joint's damping): a torque on the elbow (forearm)
    that model.passive's stop balances 1, 3 or 5 deg past a limit leaves the joint at rest
    where the stop's moment equals it to 1 % of K w (MuJoCo's impedance sigmoid against the
    quintic step, within the transition w; measured 0.65 %), at the predicted angle to 0.01 deg
    beyond the transition (measured < 1e-4 deg), the limit carrying the whole torque."""
    m = mujoco.MjModel.from_xml_path(str(FILES[key]))
    m.opt.gravity[:] = 0.0
    stops = {s.coordinate: s for s in generic_model.joint_stops}
    assert set(stops) == set(STOP_JOINTS)
    for name, side, past_deg in STOP_REST_CASES:
        stop, joint = stops[name], m.joint(name)
        qpos, dof = joint.qposadr[0], joint.dofadr[0]
        m.dof_damping[:] = 1.0  # [N m s/rad]
        m.dof_damping[dof] = 0.0
        np.testing.assert_allclose(m.jnt_range[joint.id], [stop.lower, stop.upper], atol=1e-9)
        limit = stop.lower if side == "lower" else stop.upper
        target = limit + np.radians(past_deg) * (-1.0 if side == "lower" else 1.0)
        torque = -float(stop.moment(target, 0.0))  # [N m] what the stop balances at target
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, m.key("rest").id)
        d.qpos[qpos] = limit
        d.qfrc_applied[dof] = torque
        for _ in range(4000):
            mujoco.mj_step(m, d)
        rest = d.qpos[qpos]
        where = f"{key} {name} {side} +{past_deg} deg"
        assert all(w.number == 0 for w in d.warning), where
        assert abs(d.qvel[dof]) < 1e-5 and np.abs(d.qvel).max() < 1e-3, where
        assert d.qfrc_constraint[dof] == pytest.approx(-torque, rel=1e-4), where
        error = abs(float(stop.moment(rest, 0.0)) + torque)
        assert error < 0.01 * stop.stiffness * stop.transition, (where, error)
        if np.radians(past_deg) > stop.transition:
            assert abs(rest - target) < np.radians(0.01), (where, np.degrees(rest - target))


def test_muscle_file_has_the_tension_files_stops():
    """The MuJoCo-muscle file's stops are the 3-DOF tension file's: same inertia, same limit
    parameters (its muscles' passive forces at zero excitation would confound a rest test)."""
    tension, muscles = (mujoco.MjModel.from_xml_path(str(FILES[k]))
                        for k in ("mjcf", "mjcf_muscles"))
    for name in STOP_JOINTS:
        a, b = tension.joint(name), muscles.joint(name)
        for field in ("jnt_range", "jnt_solref", "jnt_solimp"):
            np.testing.assert_array_equal(getattr(tension, field)[a.id],
                                          getattr(muscles, field)[b.id])
        assert tension.dof_invweight0[a.dofadr[0]] == pytest.approx(
            muscles.dof_invweight0[b.dofadr[0]], rel=1e-12)


def test_urdf_limits_are_the_mjcf_ranges(generic_model):
    """Every URDF <limit> is the MJCF joint's range: the stops' angles for the elbow and
    forearm, the coordinate ranges elsewhere."""
    pm = pin.buildModelFromUrdf(str(FILES["urdf"]))
    m = mujoco.MjModel.from_xml_path(str(FILES["mjcf"]))
    stops = {s.coordinate: (s.lower, s.upper) for s in generic_model.joint_stops}
    for c in generic_model.coordinates:
        i = pm.joints[pm.getJointId(c.name)].idx_q
        limits = [pm.lowerPositionLimit[i], pm.upperPositionLimit[i]]
        np.testing.assert_allclose(limits, m.jnt_range[m.joint(c.name).id], atol=1e-9)
        np.testing.assert_allclose(limits, stops.get(c.name, c.range), atol=1e-9)


def test_muscles_give_max_force_at_optimal_length():
    """Maximal activation at a posture where the string is at MuJoCo's optimal length L0 + LT
    (found by bisection along gh_elevation or elbow_flexion) gives -F_max, with F_max = K PCSA of
    the string written in the tension file."""
    m = mujoco.MjModel.from_xml_path(str(FILES["mjcf_muscles"]))
    tension = mujoco.MjModel.from_xml_path(str(FILES["mjcf"]))
    d = mujoco.MjData(m)
    checked = 0
    for i in range(m.nu):
        f_max = tension.actuator_ctrlrange[i, 1]
        assert np.isclose(m.actuator_gainprm[i, 2], f_max, rtol=1e-9)
        lr, rng_ = m.actuator_lengthrange[i], m.actuator_gainprm[i, :2]
        l0 = (lr[1] - lr[0]) / (rng_[1] - rng_[0])
        optimal = lr[0] - rng_[0] * l0 + l0
        for coordinate, span in (("gh_elevation", (0.1, 2.5)), ("elbow_flexion", (0.0, 2.5))):
            j = m.joint(coordinate).qposadr[0]

            def excess(angle):
                d.qpos[:] = 0
                d.qpos[j] = angle
                mujoco.mj_kinematics(m, d)
                mujoco.mj_comPos(m, d)
                mujoco.mj_tendon(m, d)
                return d.ten_length[m.actuator_trnid[i, 0]] - optimal

            a, b = span
            if excess(a) * excess(b) > 0:
                continue
            for _ in range(60):
                mid = 0.5 * (a + b)
                a, b = (mid, b) if excess(a) * excess(mid) > 0 else (a, mid)
            excess(0.5 * (a + b))
            d.qvel[:] = 0
            d.act[:] = 1.0
            mujoco.mj_forward(m, d)
            assert np.isclose(d.actuator_force[i], -f_max, rtol=1e-6), m.actuator(i).name
            checked += 1
            break
    assert checked >= 20, f"only {checked} strings reach their optimal length in the sweeps"


def test_urdf_loads_in_mujoco_with_the_model_mass():
    m = mujoco.MjModel.from_xml_path(str(FILES["urdf"]))
    assert m.nq == 11 and m.nmesh == 6
    assert np.isclose(m.body_mass.sum(), MODEL_MASS, rtol=1e-8)


def test_urdf_loads_in_pinocchio_with_visual_meshes():
    urdf = str(FILES["urdf"])
    pm = pin.buildModelFromUrdf(urdf)
    # Pinocchio resolves relative mesh paths against package_dirs: the URDF's folder
    visual = pin.buildGeomFromUrdf(pm, urdf, pin.GeometryType.VISUAL,
                                   package_dirs=[str(FILES["urdf"].parent)])
    assert pm.nq == 11 and visual.ngeoms == 6
    assert all(Path(g.meshPath).exists() for g in visual.geometryObjects)
    assert np.isclose(sum(i.mass for i in pm.inertias), MODEL_MASS, rtol=1e-8)


def test_urdf_loads_in_yourdfpy_with_meshes():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = yourdfpy.URDF.load(str(FILES["urdf"]), load_meshes=True)
    assert len(robot.scene.geometry) == 6
    assert set(COORDINATES) <= set(robot.actuated_joint_names)


def test_urdf_loads_in_pybullet_with_the_model_mass():
    pybullet = pytest.importorskip("pybullet", reason="pybullet not installed ([test] extra)")
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(FILES["urdf"]), physicsClientId=client)
        masses = [pybullet.getDynamicsInfo(body, link, physicsClientId=client)[0]
                  for link in range(-1, pybullet.getNumJoints(body, physicsClientId=client))]
    finally:
        pybullet.disconnect(client)
    assert np.isclose(sum(masses), MODEL_MASS, rtol=1e-8)


def test_urdf_passes_check_urdf():
    tool = shutil.which("check_urdf")
    if tool is None:
        pytest.skip("check_urdf not on PATH (cmeel-urdfdom, a Pinocchio dependency, or Debian "
                    "liburdfdom-tools)")
    result = subprocess.run([tool, str(FILES["urdf"])], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "Successfully Parsed XML" in result.stdout


def test_urdf_says_what_it_cannot_express():
    text = FILES["urdf"].read_text()
    assert "cannot express" in text and "closed loops" in text and "shoulder_elbow.xml" in text


def test_package_uses_are_unaffected_by_the_native_elements():
    """Moment arms ignore the equality tendons; package_dynamics switches the native
    equalities, springs and dampers off (the package prescribes the girdle itself)."""
    m = mujoco.MjModel.from_xml_path(str(FILES["mjcf"]))
    spec = mujoco.MjSpec.from_file(str(FILES["mjcf"]))
    for e in list(spec.equalities):
        spec.delete(e)
    for t in [t for t in spec.tendons if t.name.startswith("scapulothoracic_")]:
        spec.delete(t)
    stripped = spec.compile()
    q = np.random.default_rng(3).uniform(-0.5, 0.5, 11)
    with_native, without = MusclePaths(m), MusclePaths(stripped)
    assert with_native.string_names == without.string_names
    np.testing.assert_array_equal(with_native.moment_arms(q), without.moment_arms(q))
    np.testing.assert_array_equal(with_native.lengths(q), without.lengths(q))
    package_dynamics(m)
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_EQUALITY
    assert not m.jnt_stiffness.any() and not m.dof_damping.any()


def test_scene_renders_offscreen(tmp_path):
    """The render script in a fresh process (MUJOCO_GL is read when the GL context is made)."""
    out = tmp_path / "scene.png"
    for backend in ("egl", "osmesa"):
        result = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "render_model_files.py"),
                                 "--out", str(out)], capture_output=True, text=True,
                                env={**os.environ, "MUJOCO_GL": backend}, timeout=300)
        if result.returncode == 0:
            break
    else:
        pytest.skip(f"no offscreen GL (egl, osmesa): {result.stderr[-300:]}")
    import matplotlib.image

    picture = matplotlib.image.imread(out)[..., :3]
    background = picture[0, 0]
    differs = np.abs(picture - background).max(axis=-1) > 0.05
    assert differs.mean() > 0.05 and picture.std() > 0.05


def test_equality_tendons_are_the_fitted_spheres(generic_model):
    """Each equality tendon's rest length is its sphere's radius (through the rest landmark),
    and the sphere stays within 3 mm of the dilated ellipsoid over the fitted patch (2.2 mm at
    its edge, TS; 1.84 mm along the standard motions)."""
    from shoulder_mj.model.mjcf import SCAPULOTHORACIC_PATCH, scapulothoracic_sphere

    m = mujoco.MjModel.from_xml_path(str(FILES["mjcf"]))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    for label, ellipsoid in (("TS", generic_model.ribcage_ts), ("AI", generic_model.ribcage_ai)):
        center, radius = scapulothoracic_sphere(generic_model, label)
        assert d.ten_length[m.tendon(f"scapulothoracic_{label}").id] == pytest.approx(radius,
                                                                                     rel=1e-9)
        rng = np.random.default_rng(0)
        directions = rng.normal(size=(4000, 3))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        points = ellipsoid.center + ellipsoid.semi_axes * directions
        near = points[np.linalg.norm(points - generic_model.landmarks[label], axis=1)
                      < SCAPULOTHORACIC_PATCH]
        assert len(near) > 20
        assert np.abs(np.linalg.norm(near - center, axis=1) - radius).max() < 3e-3
