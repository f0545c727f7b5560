"""Exports: committed assets equal a fresh export; MJCF contracts; URDF loads in Pinocchio and
yourdfpy; Pinocchio = MuJoCo on landmarks, mass matrix, bias forces and inverse dynamics
(issue 2, items 4–5)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import shoulder_mj

from shoulder_mj.export import (MJCF_FILE, MJCF_GH6_FILE, MJCF_MUSCLES_FILE, SCENE_FILE, URDF_FILE,
                                export_model)
from shoulder_mj.model.mjcf import ROUND_OFF, SIGNIFICANT_DIGITS
from shoulder_mj.forward.forward_dynamics import package_dynamics
from shoulder_mj.model.definition import GENERIC_MODEL_FILE, load_model
from shoulder_mj.names import COORDINATES, MUSCLE_GROUPS
from tests.conftest import rest_constraint_levels

ASSETS = Path(__file__).resolve().parents[1] / "assets"
DATA_FILE = Path(__file__).resolve().parents[1] / "shoulder_mj" / "data" / GENERIC_MODEL_FILE


NUMBER = re.compile(r"-?\d+(?:\.\d*)?(?:e[-+]?\d+)?")


def assert_same_export(committed: str, fresh: str, where: str) -> None:
    """The texts are equal, except that a number may differ by one unit in its last written
    digit (a value that another CPU's round-off moves across a rounding boundary)."""
    if committed == fresh:
        return
    words_c, words_f = NUMBER.split(committed), NUMBER.split(fresh)
    assert words_c == words_f, f"{where}: the text differs from a fresh export"
    numbers_c = np.array([float(v) for v in NUMBER.findall(committed)])
    numbers_f = np.array([float(v) for v in NUMBER.findall(fresh)])
    last_digit = np.maximum(np.abs(numbers_c), np.abs(numbers_f)) * 10.0 ** (1 - SIGNIFICANT_DIGITS)
    worst = int(np.argmax(np.abs(numbers_c - numbers_f) - last_digit))
    assert np.all(np.abs(numbers_c - numbers_f) <= last_digit), (
        f"{where}: number {numbers_c[worst]} is {numbers_f[worst]} in a fresh export")


def test_committed_assets_match_a_fresh_export(generic_model, tmp_path):
    fresh = export_model(generic_model, tmp_path, mesh_dir="../meshes")
    committed = {URDF_FILE: ASSETS / "urdf" / URDF_FILE}
    for name in (MJCF_FILE, MJCF_GH6_FILE, MJCF_MUSCLES_FILE, SCENE_FILE):
        committed[name] = ASSETS / "mjcf" / name
    for name, path in committed.items():
        assert_same_export(path.read_text(), fresh[name].read_text(),
                           f"{path} (run `shoulder-mj export --out /tmp/x --mesh-dir ../meshes` "
                           "and copy the files into assets/urdf and assets/mjcf)")


def test_exports_do_not_carry_round_off(tmp_path):
    """Every number of the data file moved by up to 1e-15 relative (ten times a machine's
    round-off) gives the same exported numbers to one unit in the last written digit. Units flip
    only where a value lies within the nudge of a rounding boundary: sums of the data file's
    12-decimal numbers land exactly on the 10-digit grid's half points (~1 % of the numbers);
    another machine computes those exactly, see the BLAS-kernel test. Nothing below ROUND_OFF
    is written."""
    rng = np.random.default_rng(3)
    text = DATA_FILE.read_text()

    def nudge(match: re.Match) -> str:
        return repr(float(match.group(0)) * (1.0 + rng.uniform(-1e-15, 1e-15)))

    perturbed = re.sub(r"(?<![\w.])-?\d+\.\d+(?:e[-+]?\d+)?(?![\w.])", nudge, text)
    assert perturbed != text
    nudged_file = tmp_path / "nudged" / DATA_FILE.name
    nudged_file.parent.mkdir()
    nudged_file.write_text(perturbed)
    plain = export_model(load_model(), tmp_path / "plain")
    nudged = export_model(load_model(nudged_file), tmp_path / "nudged")
    for name in plain:
        plain_text, nudged_text = plain[name].read_text(), nudged[name].read_text()
        assert_same_export(plain_text, nudged_text, name)
        numbers = np.array([float(v) for v in NUMBER.findall(plain_text)])
        assert np.all((numbers == 0) | (np.abs(numbers) >= ROUND_OFF)), name
        flipped = sum(a != b for a, b in zip(NUMBER.findall(plain_text),
                                             NUMBER.findall(nudged_text)))
        assert flipped <= 0.02 * len(numbers), (name, flipped, len(numbers))


@pytest.mark.parametrize("kernel", ["Prescott", "Sandybridge", "Haswell"])
def test_exports_are_identical_under_other_blas_kernels(kernel, tmp_path):
    """Another CPU's round-off (another OpenBLAS kernel, chosen by OPENBLAS_CORETYPE in a fresh
    process) gives byte-identical files."""
    here = export_model(load_model(), tmp_path / "here")
    package_root = str(Path(shoulder_mj.__file__).resolve().parents[1])
    env = dict(os.environ, OPENBLAS_CORETYPE=kernel, PYTHONPATH=package_root)
    subprocess.run([sys.executable, "-m", "shoulder_mj.cli.main", "export", "--out",
                    str(tmp_path / kernel)], check=True, env=env, capture_output=True)
    for name, path in here.items():
        assert (tmp_path / kernel / name).read_text() == path.read_text(), (kernel, name)


def test_mjcf_contracts(mj_model, generic_model):
    m = mj_model
    assert [m.joint(i).name for i in range(m.njnt)] == list(COORDINATES)
    assert m.nu == sum(generic_model.string_counts().values())
    # the strings first, in actuator order, then the scapulothoracic equality tendons with
    # their reach limits and the backstops behind the passive stops with their brakes (issue 27)
    extra = ["scapulothoracic_TS", "scapulothoracic_TS_reach", "scapulothoracic_AI",
             "scapulothoracic_AI_reach", "elbow_flexion_backstop",
             "elbow_flexion_backstop_brake", "forearm_pronation_backstop",
             "forearm_pronation_backstop_brake"]
    assert m.ntendon == m.nu + len(extra) and list(m.actuator_trnid[:, 0]) == list(range(m.nu))
    assert [m.tendon(m.nu + i).name for i in range(len(extra))] == extra
    for i in range(m.nu):
        assert m.actuator(i).name == m.tendon(m.actuator_trnid[i, 0]).name
        group = m.actuator(i).name.rsplit("_", 1)[0]
        assert group in MUSCLE_GROUPS
        assert m.actuator_ctrlrange[i, 0] == 0.0
        assert m.actuator_ctrlrange[i, 1] == pytest.approx(
            generic_model.muscles[group].max_isometric_force
            / generic_model.string_counts()[group], rel=1e-9)
    for code in generic_model.landmarks:
        assert m.site(f"landmark_{code}").id >= 0
    for label in ("TS", "AI"):
        geom = m.geom(f"thorax_ellipsoid_{label}")
        assert geom.type == mujoco.mjtGeom.mjGEOM_ELLIPSOID
        assert m.body(int(geom.bodyid[0])).name == "thorax"
    assert np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)  # no bone contacts


def test_positive_command_pulls(mj_model):
    """A tension command on a string makes its actuator shorten the tendon: power < 0."""
    d = mujoco.MjData(mj_model)
    d.qpos[:] = 0.1
    mujoco.mj_forward(mj_model, d)
    d.ctrl[:] = 0.0
    d.ctrl[0] = 10.0
    mujoco.mj_forward(mj_model, d)
    ten_j = np.zeros((mj_model.ntendon, mj_model.nv))
    mujoco.mju_sparse2dense(ten_j, d.ten_J, mj_model.ten_J_rownnz, mj_model.ten_J_rowadr,
                            mj_model.ten_J_colind)
    np.testing.assert_allclose(d.qfrc_actuator, -10.0 * ten_j[0], atol=1e-12)


def test_rest_keyframe_satisfies_both_constraints(exported):
    for key in ("mjcf", "gh6"):
        assert np.abs(rest_constraint_levels(exported[key])).max() < 1e-9


def test_models_step_without_warnings(exported):
    for key in ("mjcf", "gh6"):
        m = mujoco.MjModel.from_xml_path(str(exported[key]))
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        for _ in range(20):
            mujoco.mj_step(m, d)
        assert all(w.number == 0 for w in d.warning), f"{key}: MuJoCo warnings {d.warning}"
        assert np.all(np.isfinite(d.qpos))


def test_gh6_at_zero_translation_is_the_3dof_model(exported):
    m3 = mujoco.MjModel.from_xml_path(str(exported["mjcf"]))
    m6 = mujoco.MjModel.from_xml_path(str(exported["gh6"]))
    for m in (m3, m6):
        m.dof_armature[:] = 0.0
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
    d3, d6 = mujoco.MjData(m3), mujoco.MjData(m6)
    rng = np.random.default_rng(1)
    idx6 = [m6.joint(n).qposadr[0] for n in COORDINATES]
    for _ in range(3):
        q, v = rng.uniform(-1, 1, 11), rng.normal(size=11)
        d3.qpos[:], d3.qvel[:] = q, v
        d6.qpos[:], d6.qvel[:] = 0, 0
        d6.qpos[idx6], d6.qvel[idx6] = q, v
        mujoco.mj_forward(m3, d3)
        mujoco.mj_forward(m6, d6)
        np.testing.assert_allclose(d6.site_xpos, d3.site_xpos, atol=1e-14)
        # the six-DOF file's tendons: the 3-DOF file's, then the slides' brakes
        np.testing.assert_allclose(d6.ten_length[:m3.ntendon], d3.ten_length, atol=1e-12)
        np.testing.assert_allclose(d6.qfrc_bias[idx6], d3.qfrc_bias, atol=1e-10)
    names = ("gh_tx", "gh_ty", "gh_tz")
    assert all(m6.joint(n).type == mujoco.mjtJoint.mjJNT_SLIDE for n in names)
    assert [m6.tendon(i).name for i in range(m3.ntendon, m6.ntendon)] == [
        f"{n}_brake" for n in names]


def test_urdf_loads_in_yourdfpy_and_pinocchio(exported):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = yourdfpy.URDF.load(str(exported["urdf"]))
    assert set(COORDINATES) <= set(robot.actuated_joint_names)
    assert "landmark_GH" in robot.link_map
    pm = pin.buildModelFromUrdf(str(exported["urdf"]))
    assert pm.nq == 11


@pytest.fixture(scope="module")
def both(exported):
    # the rigid tree: no native equalities, springs, dampers (package_dynamics) or limits
    m = package_dynamics(mujoco.MjModel.from_xml_path(str(exported["mjcf"])))
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT  # mj_inverse adds limit forces
    m.dof_armature[:] = 0.0  # the GH regularisation is not rigid-body inertia
    pm = pin.buildModelFromUrdf(str(exported["urdf"]))
    index = [pm.joints[pm.getJointId(n)].idx_q for n in COORDINATES]
    return m, mujoco.MjData(m), pm, pm.createData(), index


def _relative(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_pinocchio_equals_mujoco(both, seed):
    m, d, pm, pd, index = both
    rng = np.random.default_rng(seed)
    q, v, a = rng.uniform(-1.2, 1.2, 11), rng.normal(size=11), rng.normal(size=11)
    qp, vp, ap = (np.zeros(11) for _ in range(3))
    qp[index], vp[index], ap[index] = q, v, a
    d.qpos[:], d.qvel[:] = q, v
    mujoco.mj_forward(m, d)
    d.qacc[:] = a  # mj_forward wrote the forward-dynamics acceleration
    mujoco.mj_inverse(m, d)
    mass = np.zeros((11, 11))
    mujoco.mj_fullM(m, d, mass)
    pin.crba(pm, pd, qp)
    mass_pin = np.triu(pd.M) + np.triu(pd.M, 1).T
    assert _relative(mass_pin[np.ix_(index, index)], mass) < 1e-8
    gravity = pin.computeGeneralizedGravity(pm, pd, qp)[index]
    bias = pin.nonLinearEffects(pm, pd, qp, vp)[index]
    d0 = mujoco.MjData(m)
    d0.qpos[:] = q
    mujoco.mj_forward(m, d0)
    assert _relative(gravity, d0.qfrc_bias) < 1e-8
    assert _relative(bias, d.qfrc_bias) < 1e-8
    assert _relative(pin.rnea(pm, pd, qp, vp, ap)[index], d.qfrc_inverse) < 1e-8
    pin.framesForwardKinematics(pm, pd, qp)
    for i in range(m.nsite):
        name = m.site(i).name
        if name.startswith("landmark_"):
            np.testing.assert_allclose(pd.oMf[pm.getFrameId(name)].translation, d.site_xpos[i],
                                       atol=1e-9)


def test_string_count_option(generic_model, tmp_path):
    paths = export_model(generic_model, tmp_path, {"deltoid_acromial": 7})
    m = mujoco.MjModel.from_xml_path(str(paths[MJCF_FILE]))
    names = [m.tendon(i).name for i in range(m.ntendon)]
    assert [n for n in names if n.startswith("deltoid_acromial_")] == [
        f"deltoid_acromial_{k}" for k in range(1, 8)]
    # strings of a group are spread: distinct origins
    origins = np.array([m.site_pos[m.site(f"deltoid_acromial_{k}_origin").id] for k in range(1, 8)])
    assert np.min(np.linalg.norm(np.diff(origins, axis=0), axis=1)) > 1e-3
