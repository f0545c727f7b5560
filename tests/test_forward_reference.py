"""The compiled simulation step reproduces the pure-Python one it replaced (issue 16, speed).

tests/data/forward_reference.npz holds short runs of the thesis scenario computed by the code
before the speed-up (main at a8c3ee5: contact cap search, capsule and result assembly in
numpy, the controller assembled in numpy every step): 300 six-DOF steps without the cone,
150 with the cone, 150 3-DOF steps, every step recorded. The inputs are stored with them (the
compiled MJCF strings, the motion's knots, the glenoid, PCSAs, specific tension, the contact
and capsule parameters), so the comparison checks the simulation code alone, whatever later
changes to the model data. Every recorded quantity must agree to 1e-9 (absolute, in SI units,
relative for forces above 1 N) with the tension QP solved by ProxSuite, as the reference did;
the exact active-set solver (issue 26, the default) agrees with that within ProxSuite's own
tolerance.

Regenerate (only with the code path of the reference, on purpose):
    PYTHONPATH=<checkout> python tests/test_forward_reference.py --write
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from shoulder_mj.forward.capsule import CapsuleParameters
from shoulder_mj.forward.contact import ContactParameters, HumeralHeadContact
from shoulder_mj.kinematics.motion import Motion
from shoulder_mj.model.definition import Glenoid, load_model
from shoulder_mj.forward.simulate import ScenarioOptions, scenario_motion
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.forward.tracking import GH_MUSCLES, MuscleTracking

REFERENCE = Path(__file__).parent / "data" / "forward_reference.npz"
CASES = {  # name: (gh, stability margin, steps)
    "six_dof": ("6dof", None, 300),
    "six_dof_cone": ("6dof", 0.15, 150),
    "three_dof": ("3dof", None, 150),
}
WINDOW = (1.0, 1.6)  # [s] of the 7.2 s scapular abduction (about 25°-40° elevation)
FIELDS = ("time", "positions", "velocities", "gh_translation", "contact_force",
          "contact_moment", "contact_area", "max_pressure", "center_of_pressure", "max_strain",
          "elastic_energy", "mechanical_energy", "dissipation", "tracking_error", "tensions",
          "joint_reaction", "capsule_force")
GLENOID_VECTORS = ("center", "inferior", "superior", "posterior", "anterior", "notch")
GLENOID_SCALARS = ("humeral_head_radius", "glenoid_radius", "radius_inferior_superior",
                   "radius_posterior_anterior")
CONTACT = ("aggregate_modulus", "layer_thickness", "damping", "elements", "switch_width",
           "strain_limit", "rim_width")
CAPSULE = ("modulus", "thickness", "slack", "toe", "strings")


def inputs_of_today() -> dict[str, np.ndarray]:
    """The scenario's inputs from the model data and defaults of the running code."""
    model = load_model()
    options = ScenarioOptions(gh="6dof", window=WINDOW)
    motion = scenario_motion(options, Skeleton(model))
    contact = options.contact
    stored = {"motion_time": motion.time, "motion_q": motion.q,
              "specific_tension": np.array(model.specific_tension),
              "muscles": np.array(GH_MUSCLES),
              "pcsa": np.array([model.muscles[g].pcsa_cm2 for g in GH_MUSCLES]),
              "contact": np.array([getattr(contact, k) for k in CONTACT], dtype=float),
              "socket_depth": np.array(contact.socket_depth),
              "capsule": np.array([getattr(contact.capsule, k) for k in CAPSULE], dtype=float)}
    for name in GLENOID_VECTORS:
        stored[f"glenoid_{name}"] = getattr(model.glenoid, name)
    stored["glenoid_scalars"] = np.array([getattr(model.glenoid, k) for k in GLENOID_SCALARS])
    for gh in ("6dof", "3dof"):
        stored[f"xml_{gh}"] = np.array(_scenario_xml(model, gh == "6dof"))
    return stored


def _scenario_xml(model, six_dof: bool) -> str:
    from shoulder_mj.model.mjcf import mjcf_string

    return mjcf_string(model, model.string_counts(None), gh_translations=six_dof)


def run_case(stored, gh: str, margin: float | None, steps: int, record_every: int = 1,
             **controller) -> tuple:
    """Seat the head at the window's start and run `steps` 1 ms steps, recording each (or every
    `record_every`-th); the controller keyword arguments go to MuscleTracking (qp_solver
    "proxsuite" for the reference)."""
    model = load_model()
    glenoid = Glenoid(**{k: np.asarray(stored[f"glenoid_{k}"]) for k in GLENOID_VECTORS},
                      **dict(zip(GLENOID_SCALARS, map(float, stored["glenoid_scalars"]))))
    muscles = dict(model.muscles)
    for name, pcsa in zip(stored["muscles"], stored["pcsa"]):
        muscles[str(name)] = dataclasses.replace(muscles[str(name)], pcsa_cm2=float(pcsa))
    model = dataclasses.replace(model, glenoid=glenoid, muscles=muscles,
                                specific_tension=float(stored["specific_tension"]))
    spec = mujoco.MjSpec.from_string(str(stored[f"xml_{gh}"]))
    mj_model = spec.compile()
    mj_model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT  # as scenario_model
    q = np.asarray(stored["motion_q"])
    motion = Motion(stored["motion_time"], q, np.zeros_like(q), np.zeros_like(q))
    contact = None
    if gh == "6dof":
        values = dict(zip(CONTACT, stored["contact"].tolist()))
        values["elements"] = int(values["elements"])
        capsule = dict(zip(CAPSULE, stored["capsule"].tolist()))
        capsule["strings"] = int(capsule["strings"])
        contact = HumeralHeadContact(glenoid, ContactParameters(
            **values, socket_depth=tuple(stored["socket_depth"].tolist()),
            capsule=CapsuleParameters(**capsule, damping=0.0)))  # elastic then
    tracking = MuscleTracking(mj_model, model, motion, tuple(map(str, stored["muscles"])),
                              stability_margin=margin, **controller)
    simulation = tracking.simulation(contact)
    tracking.start(simulation)
    result = simulation.run(steps * mj_model.opt.timestep, record_every)
    return result, tracking.statistics


def _write() -> None:
    stored = inputs_of_today()
    for name, (gh, margin, steps) in CASES.items():
        result, statistics = run_case(stored, gh, margin, steps)
        for field in FIELDS:
            stored[f"{name}_{field}"] = getattr(result, field)
        stored[f"{name}_iterations"] = np.array([statistics.solves, statistics.iterations])
    REFERENCE.parent.mkdir(exist_ok=True)
    np.savez_compressed(REFERENCE, **stored)


@pytest.fixture(scope="module")
def stored():
    with np.load(REFERENCE) as data:
        return dict(data)


@pytest.mark.parametrize("name", CASES)
def test_runs_reproduce_the_reference_to_1e_9(stored, name):
    gh, margin, steps = CASES[name]
    result, statistics = run_case(stored, gh, margin, steps, qp_solver="proxsuite")
    for field in FIELDS:
        reference, value = stored[f"{name}_{field}"], getattr(result, field)
        assert value.shape == reference.shape, field
        scale = np.maximum(1.0, np.abs(np.nan_to_num(reference)))
        error = np.nan_to_num(np.abs(value - reference) / scale, nan=np.inf)
        error[np.isnan(value) & np.isnan(reference)] = 0.0
        assert error.max() <= 1e-9, f"{name}.{field}: {error.max():.2e}"
    assert statistics.solves == stored[f"{name}_iterations"][0]


@pytest.mark.parametrize("gh", ["6dof", "3dof"])
def test_the_active_set_solver_is_proxsuite_within_its_tolerance(stored, gh):
    """Issue 26: the default exact active-set solver against the ProxSuite reference over
    300 steps (0.3 s) of the scenario: tensions within 1e-6 of the largest tension, head
    translation within 1 µm, contact force within 0.1 N (measured 6.5e-8 and 4.5e-8, 1e-5 µm,
    3e-6 N: ProxSuite's eps_abs). The active set converged at every step, warm in 1-3
    iterations."""
    fast, statistics = run_case(stored, gh, None, 300)
    reference, _ = run_case(stored, gh, None, 300, qp_solver="proxsuite")
    largest = np.abs(reference.tensions).max()
    assert np.abs(fast.tensions - reference.tensions).max() <= 1e-6 * largest
    assert np.abs(fast.gh_translation - reference.gh_translation).max() <= 1e-6
    force = np.linalg.norm(fast.joint_reaction, axis=1)
    assert np.abs(force - np.linalg.norm(reference.joint_reaction, axis=1)).max() <= 0.1
    assert statistics.cold_restarts == 0 and statistics.solves == 300 + 1 + 2 * (gh == "6dof")
    assert np.abs(fast.tensions - reference.tensions).max() > 0.0  # two solvers indeed


if __name__ == "__main__" and "--write" in sys.argv:
    _write()


@pytest.mark.parametrize("gh, qp_solver, period", [
    ("6dof", "active-set", None), ("6dof", "proxsuite", None), ("3dof", "active-set", None),
    ("6dof", "active-set", 5e-3)])
def test_compiled_steps_are_the_stepwise_ones_to_the_bit(stored, gh, qp_solver, period):
    """Issue 26: between recorded samples the steps run in one compiled call
    (`tracking.tracked_steps`; with ProxSuite it hands every step back for the solve): the
    samples of a run recording every 10th step equal those of the run recording each, where
    every step goes through ForwardSimulation's Python loop, bit for bit (with ProxSuite to
    round-off: it is not always bit for bit reproducible,
    test_held_tensions_change_once_per_control_period_and_runs_repeat), also with the
    tensions held over 5 ms."""
    each, statistics = run_case(stored, gh, None, 60, qp_solver=qp_solver,
                                control_period=period)
    tenth, tenth_statistics = run_case(stored, gh, None, 60, 10, qp_solver=qp_solver,
                                       control_period=period)
    for field in FIELDS:
        a, b = getattr(each, field)[::10], getattr(tenth, field)
        if qp_solver == "active-set":
            assert np.array_equal(a, b, equal_nan=True), field
        else:
            a, b = np.nan_to_num(a), np.nan_to_num(b)
            assert np.abs(a - b).max() <= 1e-9 * max(1.0, np.abs(a).max()), field
    assert statistics.solves == tenth_statistics.solves == 60 // round(
        (period or 1e-3) / 1e-3) + 1 + 2 * (gh == "6dof")
    if qp_solver == "active-set":
        assert statistics == tenth_statistics


def test_a_control_period_of_one_step_is_the_reference(stored):
    """The zero-order hold with control_period = the 1 ms physics step solves at every step:
    the reference to 1e-9, as without the option."""
    result, _ = run_case(stored, "6dof", None, 100, control_period=1e-3, qp_solver="proxsuite")
    for field in ("positions", "tensions", "contact_force"):
        reference = stored[f"six_dof_{field}"][:101]
        scale = np.maximum(1.0, np.abs(reference))
        assert np.abs(getattr(result, field) - reference).max() <= 1e-9 * scale.max(), field


def test_held_tensions_change_once_per_control_period_and_runs_repeat(stored):
    """control_period 5 ms: the tensions are solved at steps 0, 5, 10, ... and held in
    between (2 more solves seat the head); two runs agree to round-off (ProxSuite is not
    always bit for bit reproducible, tests/test_tracking.py::test_runs_are_deterministic)."""
    first, statistics = run_case(stored, "6dof", None, 100, control_period=5e-3)
    second, _ = run_case(stored, "6dof", None, 100, control_period=5e-3)
    for field in FIELDS:
        a, b = np.nan_to_num(getattr(first, field)), np.nan_to_num(getattr(second, field))
        assert np.abs(a - b).max() <= 1e-9 * max(1.0, np.abs(a).max()), field
    changed = np.flatnonzero(np.any(np.diff(first.tensions, axis=0) != 0.0, axis=1)) + 1
    assert set(changed) <= set(range(5, 101, 5)) and len(changed) >= 15
    assert statistics.solves == 2 + 21
