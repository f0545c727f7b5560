"""Muscle-driven tracking of the GH rotations (SPEC §6, Eq 3.10–3.13): the tension QP against
the equations of motion MuJoCo integrates, a second solver, the path geometry; tracking bounds,
determinism and errors. Short windows of the 7.2 s scapular abduction, 2500 head elements."""

import mujoco
import numpy as np
import pytest

from shoulder_mj.forward.contact import ContactParameters, HumeralHeadContact
from shoulder_mj.errors import InvalidParameterError, SolverError
from shoulder_mj.dynamics.joint_reaction import ArmStringForces
from shoulder_mj.kinematics.motion import Motion
from shoulder_mj.dynamics.loadsharing import FrameQP
from shoulder_mj.names import COORDINATES
from shoulder_mj.forward.simulate import ScenarioOptions, scenario_model, scenario_motion
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.forward.tracking import (GH_MUSCLES, GH_ROTATIONS, STABILITY_MARGIN,
                                          MuscleTracking, gh_orientation_error, seat_head)
from tests.conftest import duality_gap

CONTACT = ContactParameters(damping=1e6, elements=2500)


@pytest.fixture(scope="module")
def abduction(generic_model) -> Motion:
    """The scenario's 7.2 s scapular abduction."""
    return scenario_motion(ScenarioOptions(), Skeleton(generic_model))


@pytest.fixture(scope="module")
def models(generic_model):
    return {gh: scenario_model(generic_model, gh == "6dof") for gh in ("6dof", "3dof")}


def window(motion: Motion, start: float, end: float) -> Motion:
    keep = (motion.time >= start - 1e-9) & (motion.time <= end + 1e-9)
    return Motion(motion.time[keep], motion.q[keep], motion.qdot[keep], motion.qddot[keep])


def tracked(models, generic_model, motion, gh, **options):
    controller = MuscleTracking(models[gh], generic_model, motion, **options)
    contact = HumeralHeadContact(generic_model.glenoid, CONTACT) if gh == "6dof" else None
    simulation = controller.simulation(contact)
    controller.start(simulation)
    return controller, simulation


def rotation_errors(controller, result):
    desired = np.array([controller.desired.sample(t)[0] for t in result.time])
    actual = np.column_stack([result.joint(n) for n in GH_ROTATIONS])
    return np.abs(desired - actual).max(), gh_orientation_error(desired, actual).max()


@pytest.mark.parametrize("gh", ["3dof", "6dof"])
def test_one_step_gives_the_commanded_rotation_acceleration(models, generic_model, abduction,
                                                            gh):
    """Eq 3.11: after one step of MuJoCo's integrator (semi-implicit: Δq̇/h = q̈), q̈_r = v, the
    Eq 3.12 command; with the six-DOF joint q̈_r = v - M_rr⁻¹ M_rt q̈_t exactly, the head
    acceleration coupling that L_r(q, q̇) leaves out (Eq 3.9)."""
    controller, simulation = tracked(models, generic_model, window(abduction, 3.0, 3.2), gh,
                                     stability_margin=STABILITY_MARGIN)
    m, d = models[gh], simulation.data
    mujoco.mj_forward(m, d)
    h = m.opt.timestep
    rot = [m.joint(n).dofadr[0] for n in GH_ROTATIONS]
    command = controller.desired.feedback_acceleration(
        d.time, d.qpos[[m.joint(n).qposadr[0] for n in GH_ROTATIONS]], d.qvel[rot],
        controller.tracking_rate, h)
    mass = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, mass)
    result = simulation.run(h)
    acceleration = np.diff(result.velocities, axis=0)[0] / h  # per joint, result order
    names = list(result.joint_names)
    rotation = acceleration[[names.index(n) for n in GH_ROTATIONS]]
    if gh == "6dof":
        slides = [m.joint(n).dofadr[0] for n in ("gh_tx", "gh_ty", "gh_tz")]
        head = acceleration[[names.index(n) for n in ("gh_tx", "gh_ty", "gh_tz")]]
        command = command - np.linalg.solve(mass[np.ix_(rot, rot)],
                                            mass[np.ix_(rot, slides)] @ head)
        assert np.abs(head).max() > 1e-3  # the coupling is there to be checked
    # QP tolerance 1e-6 N per string, through M_rr⁻¹ Wᵀ: measured 2.2e-6 rad/s² (3-DOF, axial
    # rotation) at the rest posture of issue 11, 1e-6 held before
    assert rotation == pytest.approx(command, rel=1e-5, abs=5e-6)


@pytest.mark.parametrize("qp_solver, margin, gap_bound", [
    ("proxsuite", STABILITY_MARGIN, 1e-5), ("proxsuite", None, 1e-5), ("active-set", None, 1e-12)])
def test_tensions_minimise_the_stress_cost(models, generic_model, abduction, qp_solver, margin,
                                           gap_bound):
    """The QP's tensions are the optimum of the same problem (the equality rows, the cone rows
    and the bounds), certified by a zero duality gap: with ProxSuite to 1e-5 of the cost
    (measured 4e-6 of 55.4; tensions 0.1 % off give 40; constraints taken as active within
    ProxSuite's eps_abs; no second solver: scipy's SLSQP, used before, stopped without
    converging under another OpenBLAS kernel), with the exact active-set solver (no cone) to
    rounding; zero on the uncontrolled actuators."""
    controller, simulation = tracked(models, generic_model, window(abduction, 2.0, 2.2), "3dof",
                                     stability_margin=margin, qp_solver=qp_solver)
    m, d = models["3dof"], simulation.data
    mujoco.mj_forward(m, d)
    v, a_p, rows, rhs = controller._problem(d.time, d)  # before the solve sets the rotor torque
    ctrl = controller.tensions(d.time, m, d)
    f = ctrl[controller.actuators]
    cone, bound = controller._cone_rows(d, controller._arm_load(d, v, a_p),
                                        controller.strings_on_arm(d))
    if cone is None:
        cone, bound = np.zeros((0, len(f))), np.zeros(0)
    weight = controller._stress_weight
    problem = FrameQP(weight, rows, rhs, -cone, -bound, controller.min_tension,
                      controller.max_tension, np.zeros((3, len(f))), np.zeros(3))
    cost, gap = duality_gap(problem, f, tolerance=controller.tolerance)
    assert gap == pytest.approx(0.0, abs=gap_bound * cost)
    assert np.abs(rows @ f - rhs).max() < 1e-6  # N m, after clipping the eps_abs box slack
    assert np.all(cone @ f - bound > -1e-6)
    others = np.setdiff1d(np.arange(m.nu), controller.actuators)
    assert np.all(ctrl[others] == 0.0) and f.max() > 10.0


def test_string_forces_on_the_arm_from_slides_match_the_path_points(models, generic_model,
                                                                     abduction):
    """U of the stability rows: -∂L/∂q_t along the gh6 slide axes against the net path-segment
    forces on the arm (joint_reaction.ArmStringForces), at a random posture."""
    m = models["6dof"]
    controller = MuscleTracking(m, generic_model, abduction)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    d.qpos[[m.joint(n).qposadr[0] for n in COORDINATES]] = rng.uniform(-0.4, 0.4, 11)
    d.qpos[[m.joint(n).qposadr[0] for n in ("gh_tx", "gh_ty", "gh_tz")]] = [3e-4, -2e-4, 5e-4]
    mujoco.mj_forward(m, d)
    geometric = ArmStringForces(m)(d).force[controller.actuators]  # rows: actuators
    assert controller.strings_on_arm(d) == pytest.approx(geometric, abs=1e-9)
    assert np.abs(geometric).max() > 0.5


@pytest.mark.parametrize("gh, coordinate_bound, orientation_bound",
                         [("3dof", 1e-6, 1e-6), ("6dof", 2e-3, 1e-3)])
def test_rotations_track_the_abduction(models, generic_model, abduction, gh, coordinate_bound,
                                       orientation_bound):
    """0.4 s around 90° elevation, no stability cone. Measured: 3-DOF 4e-9 rad (the
    feedforward is exact); six-DOF 1.8e-4 rad (orientation 2.4e-4 rad), the head-acceleration
    coupling Eq 3.9 leaves to the feedback (λ = 4/s)."""
    controller, simulation = tracked(models, generic_model, window(abduction, 3.8, 4.2), gh)
    result = simulation.run(0.4, record_every=5)
    coordinate, orientation = rotation_errors(controller, result)
    assert coordinate < coordinate_bound and orientation < orientation_bound
    assert controller.statistics.max_iterations < 50
    # near the peak load: measured 281-283 N without the cone (above 300 N with it)
    assert np.linalg.norm(result.joint_reaction, axis=1).min() > 260.0


def test_singular_start_at_the_hanging_arm(models, generic_model, abduction):
    """From rest, where the Z-Y-Z chain is singular (gh_elevation = 0, plane and axial rotation
    share an axis): the orthonormalised rows keep the QP at a few iterations and the humerus
    orientation on the motion (the coordinates' split p / a is undefined there)."""
    controller, simulation = tracked(models, generic_model, window(abduction, 0.0, 0.3), "3dof")
    result = simulation.run(0.3, record_every=10)
    coordinate, orientation = rotation_errors(controller, result)
    assert orientation < 1e-6 and coordinate < 1e-4
    assert controller.statistics.max_iterations < 50 and controller.statistics.cold_restarts == 0


def test_runs_are_deterministic(models, generic_model, abduction):
    """Two runs agree to round-off. Not always bit for bit: in some test sessions ProxSuite
    returned tensions differing by 1e-17 N for identical inputs (a vectorisation artefact),
    which the stiff head contact amplifies to 1e-10 N (6e-12 rad/s) within 0.2 s; two full
    7.2 s runs in one process came out identical."""
    runs = [tracked(models, generic_model, window(abduction, 1.0, 1.2), "6dof")[1].run(0.2)
            for _ in range(2)]
    for name in ("positions", "velocities", "tensions", "contact_force", "joint_reaction"):
        first, second = getattr(runs[0], name), getattr(runs[1], name)
        assert np.abs(second - first).max() <= 1e-9 * np.abs(first).max(), name


def test_seated_head_carries_the_load(generic_model):
    """seat_head: the passive force (cartilage, labrum, capsule) at the returned translation
    equals the requested joint reaction; a load tilted 40° at 200 N, which the bony fossa alone
    cannot hold (refused), the labrum and capsule hold."""
    contact = HumeralHeadContact(generic_model.glenoid, CONTACT)
    load = 200.0 * np.array([np.sin(0.15), 0.05, -np.cos(0.15)])
    translation = seat_head(contact, load)
    assert contact.evaluate(translation).passive_force == pytest.approx(load, abs=0.02)
    tilted = 200.0 * np.array([np.sin(0.7), 0.0, -np.cos(0.7)])
    bony = HumeralHeadContact(generic_model.glenoid, ContactParameters(
        damping=1e6, elements=2500, socket_depth=None, capsule=None))
    with pytest.raises(SolverError, match="leaves the socket"):
        seat_head(bony, tilted)
    held = contact.evaluate(seat_head(contact, tilted))
    assert held.passive_force == pytest.approx(tilted, abs=0.02)
    assert np.linalg.norm(held.force) > 0.9 * 200.0  # mostly the labrum, not the capsule


def test_minimum_activation_bounds_every_tension(models, generic_model, abduction):
    controller, simulation = tracked(models, generic_model, window(abduction, 2.0, 2.1), "3dof",
                                     min_activation=0.02)
    result = simulation.run(0.05)
    f = result.tensions[:, controller.actuators]
    assert np.all(f >= 0.02 * controller.max_tension - 1e-9)
    assert np.all(f <= controller.max_tension + 1e-9)


def test_infeasible_tracking_names_time_and_reason_and_keeps_the_samples(generic_model,
                                                                          abduction):
    """A 10 kg hand load: the muscles run out of ways to keep the joint load in the cone at
    1.83-1.84 s (1.81 s before issue 11's muscle attachments and biceps elbow wrap, 1.96 s before
    its landmarks and rest posture); the error says when and why and carries the samples before
    it."""
    heavy = scenario_model(generic_model, False, load_kg=10.0)
    controller = MuscleTracking(heavy, generic_model, window(abduction, 1.5, 2.5),
                                stability_margin=STABILITY_MARGIN)
    simulation = controller.simulation(None)
    controller.start(simulation)
    with pytest.raises(SolverError, match=r"t = 1\.8\d+ s: the tension QP is infeasible") as info:
        simulation.run(1.0, record_every=10)
    assert "outside the stability cone" in str(info.value)
    partial = info.value.partial
    assert partial.time[0] == pytest.approx(1.5)
    assert 1.7 < partial.time[-1] < 1.85  # recorded every 10 ms: 1.83 s (1.80 s before)


def test_bad_options_are_named(models, generic_model, abduction):
    m = models["3dof"]
    with pytest.raises(InvalidParameterError, match="deltoid_mid.*known: subclavius"):
        MuscleTracking(m, generic_model, abduction, muscles=("deltoid_mid",))
    with pytest.raises(InvalidParameterError, match="distinct"):
        MuscleTracking(m, generic_model, abduction, muscles=GH_MUSCLES + ("teres_major",))
    with pytest.raises(InvalidParameterError, match="tracking_rate"):
        MuscleTracking(m, generic_model, abduction, tracking_rate=0.0)
    with pytest.raises(InvalidParameterError, match="stability_margin"):
        MuscleTracking(m, generic_model, abduction, stability_margin=1.5)
    with pytest.raises(InvalidParameterError, match="min_activation"):
        MuscleTracking(m, generic_model, abduction, min_activation=1.0)
    few = MuscleTracking(m, generic_model, window(abduction, 2.0, 2.1), muscles=("supraspinatus",))
    simulation = few.simulation(None)
    few.start(simulation)
    with pytest.raises(SolverError, match="supraspinatus cannot produce the GH torques"):
        simulation.run(0.01)
