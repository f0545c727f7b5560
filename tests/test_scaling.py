"""Subject-specific scaling (SPEC §3, issue 6): Table 2.1, Eq 2.13-2.17, subject files, the
static-trial factors, and the scaled exports (Pinocchio = MuJoCo, rest posture feasible)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from shoulder_mj.cli.scaling import register
from shoulder_mj.errors import InputFileError, ShoulderModelError
from shoulder_mj.export import MJCF_FILE, URDF_FILE, export_model
from shoulder_mj.model.mjcf import mjcf_string
from shoulder_mj.model.urdf import urdf_string
from shoulder_mj.forward.forward_dynamics import package_dynamics
from shoulder_mj.io.markers import MarkerTrajectories, write_trc
from shoulder_mj.model.definition import load_model
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.scaling import (GLENOID_POINTS, SUMMARY_FILE, BodyScaling,
                                            glenoid_angles, muscle_percentage, scale, scale_model,
                                            scapula_frame)
from shoulder_mj.model.skeleton import Skeleton
from tests.conftest import rest_constraint_levels
from shoulder_mj.model.subject import Subject, generic_subject, read_subject

GENERIC_WIDTH = load_model().subject["shoulder_width_m"]  # the data file's, 2 |AA_x|


def _subject(**changes) -> Subject:
    base = dict(gender="male", height_m=1.86, weight_kg=85.5, shoulder_width_m=GENERIC_WIDTH)
    return Subject(**{**base, **changes})


# ---------------------------------------------------------------------------------------------
# Table 2.1 and Eq 2.17

TABLE_MASSES_AT_85_5_KG = {  # Table 2.1 × 85.5 kg, by hand
    "male": {"clavicle": 0.1539, "scapula": 0.7011, "humerus": 2.052, "ulna": 0.90117,
             "radius": 0.55233},
    "female": {"clavicle": 0.1539, "scapula": 0.7011, "humerus": 1.881, "ulna": 0.68913,
               "radius": 0.42237},
}


@pytest.mark.parametrize("gender, arm_kg", [("male", 3.5055), ("female", 2.9925)])
def test_table_2_1_masses(generic_model, gender, arm_kg):
    scaled = scale_model(generic_model, _subject(gender=gender))
    for body, mass in TABLE_MASSES_AT_85_5_KG[gender].items():
        assert scaled.segments[body].mass == pytest.approx(mass, rel=1e-12)
    arm = sum(scaled.segments[b].mass for b in ("humerus", "ulna", "radius"))
    assert arm == pytest.approx(arm_kg, rel=1e-12)


@pytest.mark.parametrize("gender, fractions", [
    ("male", {"humerus": (27 / 177, 0.024, 0.315, 0.14),
              "ulna": (28.3 / 177, 0.62 * 0.017, 0.275, 0.11),
              "radius": (28.3 / 177, 0.38 * 0.017, 0.275, 0.11)}),
    ("female", {"humerus": (24.3 / 161, 0.022, 0.33, 0.17),
                "ulna": (24.7 / 161, 0.62 * 0.013, 0.255, 0.14),
                "radius": (24.7 / 161, 0.38 * 0.013, 0.255, 0.14)}),
])
def test_long_bone_inertias_follow_table_2_1(generic_model, gender, fractions):
    """About the segment axis (GH→HU, HU→US, EL→RS of the scaled landmarks): the longitudinal
    value; across it, the transverse one (Table 2.1 with the subject's height and weight)."""
    height, weight = 1.72, 64.0
    scaled = scale_model(generic_model, _subject(gender=gender, height_m=height,
                                                 weight_kg=weight, shoulder_width_m=0.31))
    axes = {"humerus": ("GH", "HU"), "ulna": ("HU", "US"), "radius": ("EL", "RS")}
    for body, (length_fraction, mass_fraction, k_t, k_l) in fractions.items():
        length, mass = length_fraction * height, mass_fraction * weight
        a, b = axes[body]
        axis = scaled.landmarks[b] - scaled.landmarks[a]
        axis /= np.linalg.norm(axis)
        across = np.cross(axis, [0.3, -0.5, 0.8])
        across /= np.linalg.norm(across)
        inertia = scaled.segments[body].inertia
        assert scaled.segments[body].mass == pytest.approx(mass, rel=1e-12)
        # atol: the data file's 9-decimal rounding of the generic tensors
        assert axis @ inertia @ axis == pytest.approx((k_l * length) ** 2 * mass, abs=2e-9)
        assert across @ inertia @ across == pytest.approx((k_t * length) ** 2 * mass, abs=2e-9)
        assert np.linalg.norm(inertia @ axis - (axis @ inertia @ axis) * axis) < 2e-9


def test_muscle_percentage_of_the_generic_body():
    bmi = 85.5 / 1.86**2
    assert muscle_percentage("male", bmi) == pytest.approx(0.7767, abs=5e-5)
    assert muscle_percentage("female", bmi) == pytest.approx(0.6736, abs=5e-5)


def test_pcsa_scaled_by_r_m_unless_given(generic_model, tmp_path):
    subject = _subject(gender="female", weight_kg=60.0, pcsa_cm2={"supraspinatus": 10.42})
    scaled = scale_model(generic_model, subject)
    bmi = 60.0 / 1.86**2
    ratio = (1.08 - 0.0203 * bmi + 0.000156 * bmi**2) / (1.09 - 0.0149 * 85.5 / 1.86**2
                                                         + 0.00009 * (85.5 / 1.86**2) ** 2)
    for name, group in scaled.muscles.items():
        expected = 10.42 if name == "supraspinatus" else \
            generic_model.muscles[name].pcsa_cm2 * ratio
        assert group.pcsa_cm2 == pytest.approx(expected, rel=1e-12)
        assert group.max_isometric_force == pytest.approx(33.011 * expected, rel=1e-12)
    m = mujoco.MjModel.from_xml_path(str(export_model(scaled, tmp_path, 2)[MJCF_FILE]))
    upper = m.actuator_ctrlrange[m.actuator("supraspinatus_1").id, 1]
    assert upper == pytest.approx(33.011 * 10.42 / 2, rel=1e-10)


# ---------------------------------------------------------------------------------------------
# skeletal morphology, ribcage, identity (Eq 2.13-2.14)

SUBJECTS = {
    "tall_wide": dict(height_m=1.98, weight_kg=110.0, shoulder_width_m=0.40),
    "short_narrow": dict(gender="female", height_m=1.52, weight_kg=48.0, shoulder_width_m=0.27),
    "width_only": dict(shoulder_width_m=0.36),
}


@pytest.mark.parametrize("name", SUBJECTS)
def test_scaled_ts_and_ai_lie_on_their_ellipsoids(generic_model, name):
    subject = _subject(**SUBJECTS[name])
    scaled = scale_model(generic_model, subject)
    s = np.array([subject.shoulder_width_m / GENERIC_WIDTH] * 2 + [subject.height_m / 1.86])
    np.testing.assert_allclose(scaled.ribcage.center, s * generic_model.ribcage.center,
                               rtol=1e-15)
    assert np.array_equal(scaled.ribcage.semi_axes, generic_model.ribcage.semi_axes)
    assert abs(scaled.ribcage_ts.level(scaled.landmarks["TS"])) < 1e-12
    assert abs(scaled.ribcage_ai.level(scaled.landmarks["AI"])) < 1e-12
    # the rest posture stays feasible in the exported kinematics (Pinocchio from the URDF)
    np.testing.assert_allclose(Skeleton(scaled).constraints(np.zeros(11)), 0.0, atol=1e-9)


def _assert_same(a, b, where: str) -> None:
    """Every array and number in two model parts equal, recursively."""
    if dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            _assert_same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for key in a:
            _assert_same(a[key], b[key], f"{where}[{key}]")
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray):
        assert np.array_equal(a, b), where
    else:
        assert a == b, where


def test_identity_scaling_reproduces_the_generic_model(generic_model):
    scaled = scale_model(generic_model, generic_subject(generic_model))
    for part in ("landmarks", "landmark_bodies", "coordinates", "ribcage", "glenoid",
                 "obstacles", "specific_tension"):
        _assert_same(getattr(scaled, part), getattr(generic_model, part), part)
    for body, segment in scaled.segments.items():
        generic = generic_model.segments[body]
        for f in ("mass", "com", "inertia"):
            _assert_same(getattr(segment, f), getattr(generic, f), f"{body}.{f}")
    for name, group in scaled.muscles.items():
        _assert_same(dataclasses.replace(group, parameter_source="", geometry_source=""),
                     dataclasses.replace(generic_model.muscles[name], parameter_source="",
                                         geometry_source=""), name)
    counts = generic_model.string_counts()

    def body(text: str) -> str:  # the exports without their provenance comment
        return "\n".join(line for line in text.splitlines() if "<!-- Generated" not in line)

    assert body(urdf_string(scaled, counts)) == body(urdf_string(generic_model, counts))
    assert body(mjcf_string(scaled, counts, True)) == body(mjcf_string(generic_model, counts, True))


def test_scaling_does_not_touch_the_generic_model(generic_model):
    before = {c: p.copy() for c, p in generic_model.landmarks.items()}
    inertia = generic_model.segments["scapula"].inertia.copy()
    scale_model(generic_model, _subject(**SUBJECTS["tall_wide"], glenoid_version=0.2))
    assert all(np.array_equal(before[c], p) for c, p in generic_model.landmarks.items())
    assert np.array_equal(inertia, generic_model.segments["scapula"].inertia)


def test_tall_heavy_subject_is_longer_and_heavier(generic_model):
    subject = _subject(height_m=1.95, weight_kg=100.0, shoulder_width_m=0.36)
    scaled = scale_model(generic_model, subject)
    for body, mass in TABLE_MASSES_AT_85_5_KG["male"].items():
        assert scaled.segments[body].mass == pytest.approx(mass * 100 / 85.5, rel=1e-12)
        assert scaled.segments[body].mass > generic_model.segments[body].mass
    s = np.array([0.36 / GENERIC_WIDTH, 0.36 / GENERIC_WIDTH, 1.95 / 1.86])
    for code, p in generic_model.landmarks.items():
        if code not in GLENOID_POINTS:  # those are turned back to the generic angles
            np.testing.assert_allclose(scaled.landmarks[code], s * p, rtol=1e-15, atol=1e-17)
    summary = _summary(generic_model, subject)
    for body, fraction in (("humerus", 27 / 177), ("ulna", 28.3 / 177), ("radius", 28.3 / 177)):
        assert summary["segments"][body]["table_2_1_length_m"] == pytest.approx(fraction * 1.95)
        assert scaled.segment_length(body) > generic_model.segment_length(body)


def test_isotropic_scaling_scales_every_string_length(generic_model, tmp_path):
    """S = s·1 maps the whole model by a similarity: every muscle string (wrapping included),
    and every fibre and tendon slack length, at any posture is s times the generic one."""
    factor = 1.1
    scaled = scale_model(generic_model, _subject(height_m=1.86 * factor,
                                                 shoulder_width_m=GENERIC_WIDTH * factor))
    models = []
    for name, model in (("generic", generic_model), ("scaled", scaled)):
        path = export_model(model, tmp_path / name, 2)[MJCF_FILE]
        models.append(mujoco.MjModel.from_xml_path(str(path)))
    rng = np.random.default_rng(3)
    for q in (np.zeros(11), rng.uniform(-0.5, 0.5, 11), rng.uniform(-0.5, 0.5, 11)):
        lengths = []
        for m in models:
            d = mujoco.MjData(m)
            d.qpos[:] = q
            mujoco.mj_forward(m, d)
            lengths.append(d.ten_length[m.actuator_trnid[:, 0]])  # the muscle strings
        np.testing.assert_allclose(lengths[1], factor * lengths[0], rtol=1e-9)
    for name, group in scaled.muscles.items():
        generic = generic_model.muscles[name]
        assert group.optimal_fiber_length == pytest.approx(factor * generic.optimal_fiber_length)
        assert group.tendon_slack_length == pytest.approx(factor * generic.tendon_slack_length)


def test_cylinder_radius_keeps_the_cross_section_area():
    """Image of a circle of radius r normal to a random axis, projected normal to the image
    axis: its area (shoelace) is π r'²."""
    rng = np.random.default_rng(7)
    scaling = BodyScaling(np.array([1.2, 0.9, 1.1]), np.zeros(3))
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    u = np.cross(axis, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    angles = np.linspace(0, 2 * np.pi, 20001)[:-1]
    circle = 0.02 * (np.outer(np.cos(angles), u) + np.outer(np.sin(angles), v))
    image = scaling.point(circle)
    new_axis, _ = scaling.direction(axis)
    e1 = np.cross(new_axis, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(new_axis, e1)
    x, y = image @ e1, image @ e2
    area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    assert area == pytest.approx(np.pi * scaling.cylinder_radius(0.02, axis) ** 2, rel=1e-6)
    along_z = BodyScaling(np.array([1.2, 0.9, 1.1]), np.zeros(3))
    assert along_z.cylinder_radius(0.02, np.array([0.0, 0.0, 1.0])) == pytest.approx(
        0.02 * math.sqrt(1.2 * 0.9))


# ---------------------------------------------------------------------------------------------
# glenoid (Eq 2.15-2.16)


def test_glenoid_angles_of_a_constructed_scapula():
    """A scapula built in a known frame (then turned and moved at random) gives back the
    inclination and version it was built with."""
    inclination, version = math.radians(12.0), math.radians(-7.0)
    local = {"SN": np.zeros(3), "TS": np.array([-0.1, 0.0, 0.0]),
             "AI": np.array([-0.05, 0.0, -0.12]),
             "IG": np.array([0.01, 0.0, 0.0]),
             "PG": np.array([0.02, 0.0, 0.0])}
    local["SG"] = local["IG"] + 0.039 * np.array([math.sin(inclination), 0.3,
                                                  math.cos(inclination)])
    local["AG"] = local["PG"] + 0.029 * np.array([-math.sin(version), math.cos(version), -0.2])
    turn = Rotation.random(random_state=5).as_matrix()
    shift = np.array([0.15, -0.04, 0.01])
    landmarks = {c: turn @ p + shift for c, p in local.items()}
    angles = glenoid_angles(landmarks)
    assert angles.inclination == pytest.approx(inclination, abs=1e-14)
    assert angles.version == pytest.approx(version, abs=1e-14)
    np.testing.assert_allclose(scapula_frame(landmarks), turn, atol=1e-14)


@pytest.mark.parametrize("body", [{}, SUBJECTS["tall_wide"]])
def test_glenoid_turns_by_the_requested_angles(generic_model, body):
    generic = glenoid_angles(generic_model.landmarks)
    change = (math.radians(10.0), math.radians(-8.0))
    subject = _subject(**body, glenoid_inclination=generic.inclination + change[0],
                       glenoid_version=generic.version + change[1])
    result = scale(generic_model, subject)
    lm = result.model.landmarks
    after = glenoid_angles(lm)
    assert after.inclination - generic.inclination == pytest.approx(change[0], abs=1e-12)
    assert after.version - generic.version == pytest.approx(change[1], abs=1e-12)
    assert result.glenoid == after
    # rigid rotation about GH by the reported angles, built here with scipy
    s = np.array([subject.shoulder_width_m / GENERIC_WIDTH] * 2 + [subject.height_m / 1.86])
    unrotated = {code: s * p for code, p in generic_model.landmarks.items()}  # Eq 2.13 only
    frame = scapula_frame(lm)
    theta_y, theta_z = result.glenoid_rotation
    rotation = frame @ (Rotation.from_rotvec([0, 0, theta_z]) * Rotation.from_rotvec(
        [0, theta_y, 0])).as_matrix() @ frame.T
    for code in GLENOID_POINTS:
        expected = lm["GH"] + rotation @ (unrotated[code] - lm["GH"])
        np.testing.assert_allclose(lm[code], expected, atol=1e-15)
    # the stability cone (apex GH, axis GH→GC) turns with the fossa
    gl = result.model.glenoid
    old_axis = unrotated["GC"] - unrotated["GH"]
    np.testing.assert_allclose(gl.center - lm["GH"], rotation @ old_axis, atol=1e-15)
    unrotated_glenoid = dataclasses.replace(
        gl, inferior=unrotated["IG"], superior=unrotated["SG"], posterior=unrotated["PG"],
        anterior=unrotated["AG"])
    np.testing.assert_allclose(gl.axes, rotation @ unrotated_glenoid.axes, atol=1e-12)
    for code in ("SN", "TS", "AI", "GH", "AC"):
        np.testing.assert_array_equal(lm[code], unrotated[code])


def test_scaling_twice_equals_scaling_once(generic_model):
    first = _subject(gender="female", height_m=1.65, weight_kg=60.0, shoulder_width_m=0.30)
    second = _subject(height_m=1.95, weight_kg=95.0, shoulder_width_m=0.37,
                      glenoid_inclination=math.radians(50.0))
    twice = scale_model(scale_model(generic_model, first), second)
    once = scale_model(generic_model, second)
    for code in once.landmarks:  # the glenoid is turned to the target in both, but a turn
        if code not in GLENOID_POINTS:  # then an anisotropic S is not an S then a turn
            np.testing.assert_allclose(twice.landmarks[code], once.landmarks[code], atol=1e-15)
    assert glenoid_angles(twice.landmarks).inclination == pytest.approx(math.radians(50.0),
                                                                       abs=1e-12)
    for body in once.segments:
        np.testing.assert_allclose(twice.segments[body].inertia, once.segments[body].inertia,
                                   rtol=1e-12, atol=1e-18)
        assert twice.segments[body].mass == pytest.approx(once.segments[body].mass, rel=1e-14)
    for name in once.muscles:
        assert twice.muscles[name].pcsa_cm2 == pytest.approx(once.muscles[name].pcsa_cm2,
                                                             rel=1e-14)


# ---------------------------------------------------------------------------------------------
# the scaled exports


@pytest.fixture(scope="module")
def scaled_exports(generic_model, tmp_path_factory):
    subject = _subject(gender="female", height_m=1.68, weight_kg=63.0, shoulder_width_m=0.30,
                       glenoid_inclination=math.radians(45.0), glenoid_version=math.radians(-2))
    return export_model(scale_model(generic_model, subject), tmp_path_factory.mktemp("scaled"))


def test_scaled_mjcf_and_urdf_agree(scaled_exports):
    # the rigid tree: no native equalities, springs, dampers (package_dynamics) or limits
    m = package_dynamics(mujoco.MjModel.from_xml_path(str(scaled_exports[MJCF_FILE])))
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT  # mj_inverse adds limit forces
    m.dof_armature[:] = 0.0  # the GH regularisation is not rigid-body inertia
    d = mujoco.MjData(m)
    pm = pin.buildModelFromUrdf(str(scaled_exports[URDF_FILE]))
    pd = pm.createData()
    index = [pm.joints[pm.getJointId(n)].idx_q for n in COORDINATES]
    rng = np.random.default_rng(11)
    for _ in range(3):
        q, v, a = rng.uniform(-1.2, 1.2, 11), rng.normal(size=11), rng.normal(size=11)
        qp, vp, ap = (np.zeros(11) for _ in range(3))
        qp[index], vp[index], ap[index] = q, v, a
        d.qpos[:], d.qvel[:] = q, v
        mujoco.mj_forward(m, d)
        d.qacc[:] = a
        mujoco.mj_inverse(m, d)
        mass = np.zeros((11, 11))
        mujoco.mj_fullM(m, d, mass)
        pin.crba(pm, pd, qp)
        mass_pin = np.triu(pd.M) + np.triu(pd.M, 1).T
        tau = pin.rnea(pm, pd, qp, vp, ap)[index]
        assert np.abs(mass_pin[np.ix_(index, index)] - mass).max() <= 1e-8 * np.abs(mass).max()
        assert np.abs(tau - d.qfrc_inverse).max() <= 1e-8 * np.abs(d.qfrc_inverse).max()


def test_scaled_mjcf_steps_and_rests_on_the_ribcage(scaled_exports):
    assert np.abs(rest_constraint_levels(scaled_exports[MJCF_FILE])).max() < 1e-9
    m = mujoco.MjModel.from_xml_path(str(scaled_exports[MJCF_FILE]))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("rest").id)
    for _ in range(20):
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning)


# ---------------------------------------------------------------------------------------------
# static marker trial

STANDARD_MARKERS = ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL", "RS", "US")


def _chain(lm: dict, s: dict) -> dict:
    """Per-segment isotropic scaling written out by hand (thesis: one factor per segment)."""
    out = {c: s["thorax"] * lm[c] for c in ("IJ", "PX", "C7", "T8")}
    sc = s["thorax"] * lm["SC"]
    ac = sc + s["clavicle"] * (lm["AC"] - lm["SC"])
    gh = ac + s["scapula"] * (lm["GH"] - lm["AC"])
    out.update(SC=sc, AC=ac, AA=ac + s["scapula"] * (lm["AA"] - lm["AC"]), GH=gh)
    out.update({c: ac + s["scapula"] * (lm[c] - lm["AC"]) for c in ("TS", "AI", "SN")})
    out.update({c: gh + s["humerus"] * (lm[c] - lm["GH"]) for c in ("EM", "EL", "HU")})
    out["US"] = out["HU"] + s["ulna"] * (lm["US"] - lm["HU"])
    out["RS"] = out["EL"] + s["radius"] * (lm["RS"] - lm["EL"])
    return out


def _write_trial(path, positions: dict, names, seed=2) -> None:
    rng = np.random.default_rng(seed)
    turn, shift = Rotation.random(random_state=seed).as_matrix(), rng.normal(size=3)
    frames = np.array([[turn @ positions[n] + shift for n in names]] * 4)
    frames[1, 0] = np.nan  # a missing sample is skipped
    write_trc(path, MarkerTrajectories(tuple(names), np.arange(4) / 100, frames, 100.0))


def test_static_trial_gives_one_factor_per_segment(generic_model, tmp_path):
    factors = {"thorax": 1.05, "clavicle": 0.93, "scapula": 1.1, "humerus": 1.07, "ulna": 0.96,
               "radius": 1.02}
    truth = _chain(generic_model.landmarks, factors)
    _write_trial(tmp_path / "static.trc", truth, STANDARD_MARKERS)
    (tmp_path / "subject.toml").write_text('height_m = 1.80\nstatic_trial = "static.trc"\n')
    result = scale(generic_model, read_subject(tmp_path / "subject.toml", generic_model))
    for body, factor in factors.items():
        # rtol: the data file's HU is the EM-EL midpoint to 9 decimals, the trial's is exact
        np.testing.assert_allclose(result.body_scalings[body].factors, factor, rtol=1e-9)
    for code, p in truth.items():
        np.testing.assert_allclose(result.model.landmarks[code], p, atol=1e-10)
    assert abs(result.model.ribcage_ts.level(result.model.landmarks["TS"])) < 1e-12
    assert abs(result.model.ribcage_ai.level(result.model.landmarks["AI"])) < 1e-12


def test_static_trial_without_a_segment_takes_the_parent_factor(generic_model, tmp_path):
    factors = {"thorax": 1.05, "clavicle": 0.93, "scapula": 1.1, "humerus": 1.07, "ulna": 0.96,
               "radius": 1.02}
    names = [n for n in STANDARD_MARKERS if n not in ("SC", "US")]
    _write_trial(tmp_path / "static.trc", _chain(generic_model.landmarks, factors), names)
    (tmp_path / "subject.toml").write_text('static_trial = "static.trc"\n')
    result = scale(generic_model, read_subject(tmp_path / "subject.toml", generic_model))
    np.testing.assert_allclose(result.body_scalings["clavicle"].factors, 1.05, rtol=1e-9)
    np.testing.assert_allclose(result.body_scalings["ulna"].factors, 1.07, rtol=1e-9)
    assert "clavicle thorax's (no two markers on SC, AC)" in result.method
    names = [n for n in STANDARD_MARKERS if n not in ("IJ", "PX", "C7", "T8")]
    _write_trial(tmp_path / "static.trc", generic_model.landmarks, names)
    with pytest.raises(InputFileError, match=r"static\.trc: no marker pair fixes the thorax"):
        scale(generic_model, read_subject(tmp_path / "subject.toml", generic_model))


# ---------------------------------------------------------------------------------------------
# subject files and the command line


def test_example_subject_file_reads(generic_model):
    path = Path(__file__).resolve().parents[1] / "examples" / "subject.toml"
    subject = read_subject(path, generic_model)
    assert (subject.gender, subject.height_m, subject.weight_kg) == ("female", 1.65, 62.0)
    assert subject.glenoid_inclination == pytest.approx(math.radians(20.6))
    assert dict(subject.pcsa_cm2)["teres_minor"] == 3.40


def test_omitted_keys_take_the_generic_values(generic_model, tmp_path):
    path = tmp_path / "subject.toml"
    path.write_text("weight_kg = 70\n")
    subject = read_subject(path, generic_model)
    assert subject == dataclasses.replace(generic_subject(generic_model), weight_kg=70.0,
                                          source=str(path))


@pytest.mark.parametrize("text, field", [
    ("height_m = 0", "height_m"), ("height_m = 2.6", "height_m"), ("height_m = -1.7", "height_m"),
    ("weight_kg = 19.9", "weight_kg"), ("weight_kg = 301", "weight_kg"),
    ("shoulder_width_m = 0.1", "shoulder_width_m"), ('shoulder_width_m = "wide"',
                                                     "shoulder_width_m"),
    ("shoulder_width_m = nan", "shoulder_width_m"), ('gender = "man"', "gender"),
    ("gender = true", "gender"), ("glenoid_inclination_deg = 95", "glenoid_inclination_deg"),
    ('glenoid_version_deg = "x"', "glenoid_version_deg"),
    ("[pcsa_cm2]\ndeltoid_mid = 10", "deltoid_mid"),
    ("[pcsa_cm2]\nsupraspinatus = 0", "supraspinatus"),
    ("[pcsa_cm2]\nsupraspinatus = -3.0", "supraspinatus"), ("pcsa_cm2 = 5", "pcsa_cm2"),
    ("heigth_m = 1.8", "heigth_m"), ('static_trial = "missing.trc"', "static_trial"),
    ("height_m = ", "TOML"),
    ('[gh_estimate]\ngh_em_m = -0.25\ngh_el_m = 0.24\ntrial = "ABD02.trc"', "gh_estimate.gh_em_m"),
    ('[gh_estimate]\ngh_em_m = 0.25\ngh_el_m = nan\ntrial = "ABD02.trc"', "gh_estimate.gh_el_m"),
    ('[gh_estimate]\ngh_em_m = 0.25\ngh_el_m = "long"\ntrial = "A.trc"', "gh_estimate.gh_el_m"),
    ('[gh_estimate]\ngh_em_m = 0.25\ntrial = "ABD02.trc"', "gh_estimate.gh_el_m"),
    ("[gh_estimate]\ngh_em_m = 0.25\ngh_el_m = 0.24", "gh_estimate.trial"),
    ("gh_estimate = 0.25", "gh_estimate"),
    ("[marker_points]\nAA = [0.03, 0.02, 0.0]", "marker_points.AA"),
    ("[marker_points]\nIJ = [0.001, 0.0, 0.0]", "marker_points.IJ"),
    ("[marker_points]\nXX = [0.001, 0.0, 0.0]", "marker_points.XX"),
    ('[marker_points]\nAA = [0.001, "x", 0.0]', "marker_points.AA"),
    ("[marker_points]\nAA = [0.001, 0.0]", "marker_points.AA"),
    ("marker_points = 0.01", "marker_points"),
])
def test_bad_subject_files_name_the_field_and_the_file(generic_model, tmp_path, text, field):
    path = tmp_path / "bad_subject.toml"
    path.write_text(text + "\n")
    with pytest.raises(InputFileError) as info:
        read_subject(path, generic_model)
    assert str(path) in str(info.value) and field in str(info.value)
    assert "\n" not in str(info.value)  # one line


def _summary(model, subject) -> dict:
    from shoulder_mj.kinematics.scaling import scaling_summary

    return json.loads(json.dumps(scaling_summary(scale(model, subject))))


def _run(argv):
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    args.func(args)


def test_cli_scale_writes_models_and_summary(generic_model, tmp_path):
    path = tmp_path / "subject.toml"
    path.write_text('gender = "female"\nheight_m = 1.62\nweight_kg = 58\nshoulder_width_m = 0.3\n'
                    "[pcsa_cm2]\nteres_minor = 3.4\n")
    _run(["scale", str(path), "--out", str(tmp_path / "out"), "--strings", "2"])
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "out" / MJCF_FILE))
    assert m.nu == 2 * 42
    assert pin.buildModelFromUrdf(str(tmp_path / "out" / URDF_FILE)).nq == 11
    summary = json.loads((tmp_path / "out" / SUMMARY_FILE).read_text())
    bmi = 58 / 1.62**2
    assert summary["muscle_percentage"]["subject"] == pytest.approx(
        1.08 - 0.0203 * bmi + 0.000156 * bmi**2)
    assert summary["arm_mass_kg"] == pytest.approx(0.022 * 58 + 0.013 * 58)
    humerus, length, mass = summary["segments"]["humerus"], 24.3 / 161 * 1.62, 0.022 * 58
    assert humerus["table_2_1_length_m"] == pytest.approx(length)
    assert humerus["longitudinal_inertia_kg_m2"] == pytest.approx((0.17 * length) ** 2 * mass,
                                                                  abs=2e-9)
    assert humerus["transverse_inertia_kg_m2"] == pytest.approx((0.33 * length) ** 2 * mass,
                                                                abs=2e-9)
    assert summary["muscles"]["teres_minor"]["pcsa_cm2"] == 3.4
    rib = summary["ribcage"]
    for label in ("ts", "ai"):  # the dilation puts the exported landmark on the exported geom
        geom = m.geom(f"thorax_ellipsoid_{label.upper()}")
        np.testing.assert_allclose(m.geom_size[geom.id], np.add(rib["semi_axes_m"],
                                                                rib[f"dilation_{label}_m"]))
    assert set(summary) >= {"scale_factors", "glenoid", "segments", "subject"}
    assert summary["glenoid"]["inclination_deg"] == pytest.approx(
        summary["glenoid"]["generic_inclination_deg"], abs=1e-9)


def test_cli_scale_bad_subject_is_a_model_error(tmp_path):
    path = tmp_path / "subject.toml"
    path.write_text("weight_kg = 500\n")
    with pytest.raises(ShoulderModelError, match="weight_kg"):
        _run(["scale", str(path), "--out", str(tmp_path / "out")])
