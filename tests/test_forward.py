"""Six-DOF GH forward dynamics in MuJoCo (SPEC §6): static equilibria against quadratures of the
layer model, energy bookkeeping, determinism, the process-wide callback, prescribed joints."""

import mujoco
import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from shoulder_mj.forward.capsule import CapsuleParameters
from shoulder_mj.forward.contact import (ContactParameters, HumeralHeadContact, axisymmetric_force,
                                         fossa_energy)
from shoulder_mj.errors import InvalidParameterError, SolverError
from shoulder_mj.forward.forward_dynamics import (GH_TRANSLATIONS, ContactForce, ForwardSimulation,
                                                  PrescribedMotion, welded_model)
from shoulder_mj.names import COORDINATES
from shoulder_mj.forward.tracking import GH_ROTATIONS

R_H, R_G = 0.030, 0.032
ARM_WEIGHT = 35.7  # [N], thesis ch. 3


@pytest.fixture(scope="module")
def contact(generic_model):
    return HumeralHeadContact(generic_model.glenoid)


def translations_only(exported, timestep=5e-4):
    """The gh6 model with every rotation welded, RK4 (the contact at every stage)."""
    model = welded_model(exported["gh6"])
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.timestep = timestep
    return model


def glenoid_axes_in_world(simulation: ForwardSimulation) -> np.ndarray:
    mujoco.mj_forward(simulation.mj_model, simulation.data)
    cf = simulation.contact_force
    return simulation.data.xmat[cf.scapula].reshape(3, 3) @ cf.glenoid_axes


def press(simulation: ForwardSimulation, load: float, duration: float = 0.3):
    """Gravity off, a constant force `load` [N] on the humerus along the fossa normal (medial),
    from rest at the touching posture."""
    simulation.mj_model.opt.gravity[:] = 0.0
    simulation.reset()
    axes = glenoid_axes_in_world(simulation)
    simulation.data.xfrc_applied[simulation.contact_force.humerus, :3] = load * axes[:, 2]
    return simulation.run(duration, record_every=50)


def test_static_arm_weight_settles_on_the_analytic_penetration(exported, contact):
    """The thesis's arm weight pressed into the fossa: the contact force equals the load and the
    penetration is where the layer's integrated pressure equals it."""
    result = press(ForwardSimulation(translations_only(exported), contact), ARM_WEIGHT)
    assert result.contact_force[-1] == pytest.approx([0.0, 0.0, -ARM_WEIGHT], abs=2e-3)
    depth = brentq(lambda x: axisymmetric_force(contact.layer, x, R_H, R_G) - ARM_WEIGHT,
                   1e-5, 1e-3,
                   xtol=1e-12)
    penetration = np.linalg.norm(result.gh_translation[-1] - contact.glenoid_center) - (R_G - R_H)
    assert penetration == pytest.approx(depth, rel=5e-3)
    assert 0.16e-3 < depth < 0.18e-3  # 0.17 mm, 4.9 % strain under the arm weight
    assert np.abs(result.velocities[-1]).max() < 1e-4


def test_static_rim_load_matches_fine_quadrature(exported, contact):
    """400 N: the patch overlaps the fossa rim; the equilibrium penetration against -dV/dδ of a
    quadrature independent of the element rings (one Newton step from the simulated one)."""
    load = 400.0
    result = press(ForwardSimulation(translations_only(exported), contact), load)
    assert result.contact_force[-1] == pytest.approx([0.0, 0.0, -load], abs=0.05)
    simulated = result.gh_translation[-1, 2]
    assert np.abs(result.gh_translation[-1, :2]).max() < 2e-6  # symmetric fossa: stays centred
    h = 1e-8

    def force(depth):
        return (fossa_energy(contact, depth + h) - fossa_energy(contact, depth - h)) / (2 * h)

    stiffness = (force(simulated + 1e-6) - force(simulated - 1e-6)) / 2e-6
    reference = simulated - (force(simulated) - load) / stiffness
    assert simulated == pytest.approx(reference, rel=5e-3)
    assert 0.15 < result.max_strain[-1] < 0.25


def drop(exported, contact: HumeralHeadContact, velocity: tuple[float, float, float]):
    """Drop the head 0.2 mm into the glenoid under 2 g pointing into it and slightly inferior,
    with ``velocity`` [m/s, glenoid axes]; 0.3 s."""
    simulation = ForwardSimulation(translations_only(exported), contact)
    simulation.reset()
    axes = glenoid_axes_in_world(simulation)
    simulation.mj_model.opt.gravity[:] = 2 * 9.81 * axes @ np.array([0.15, 0.05, 1.0])
    simulation.reset(translation=(0.0, 0.0, -0.2e-3), translation_velocity=velocity)
    return simulation.run(0.3)


def bounce(exported, glenoid, damping: float, **passive):
    """The drop with a slow tangential velocity: the patch slides up to the rim and back.
    passive: ContactParameters fields (by default the bony fossa alone, no labrum, no
    capsule)."""
    passive = {"socket_depth": None, "capsule": None} | passive
    contact = HumeralHeadContact(glenoid, ContactParameters(damping=damping, **passive))
    return drop(exported, contact, (0.01, 0.005, 0.05))


def test_energy_is_conserved_without_damping(exported, generic_model):
    result = bounce(exported, generic_model.glenoid, damping=0.0)
    exchanged = np.ptp(result.mechanical_energy - result.elastic_energy)  # kinetic + gravity
    drift = np.abs(result.mechanical_energy - result.mechanical_energy[0]).max()
    assert exchanged > 0.05  # about 57 mJ go through the cartilage and back
    assert drift < 2e-4 * exchanged
    # the patch reached the fossa rim, where the window's energy gradient acts
    rim = np.linalg.norm(result.center_of_pressure[:, :2] / [0.0195, 0.0145], axis=1)
    assert np.nanmax(rim) > 0.9
    assert np.all(result.dissipation == 0.0)


def test_damping_never_creates_energy(exported, generic_model):
    result = bounce(exported, generic_model.glenoid, damping=ContactParameters().damping)
    energy = result.mechanical_energy - result.mechanical_energy[0]
    assert np.all(result.dissipation >= 0.0)
    assert np.diff(energy).max() < 1e-6 * np.abs(energy).max()  # never increases
    dissipated = np.sum(0.5 * (result.dissipation[1:] + result.dissipation[:-1])
                        * np.diff(result.time))
    assert -energy[-1] == pytest.approx(dissipated, rel=1e-2)  # E(0) - E(t) = ∫ dissipation
    assert -energy[-1] > 0.02


def test_runs_are_deterministic_and_leave_no_callback(exported, contact):
    first = press(ForwardSimulation(translations_only(exported), contact), 100.0, 0.05)
    assert mujoco.get_mjcb_passive() is None
    second = press(ForwardSimulation(translations_only(exported), contact), 100.0, 0.05)
    assert mujoco.get_mjcb_passive() is None
    for name in ("positions", "velocities", "contact_force", "contact_moment", "max_pressure"):
        assert np.array_equal(getattr(first, name), getattr(second, name))


def test_a_replaced_data_is_the_one_simulated(exported, contact):
    """The compiled step takes views of `data` made once; a run after `data` was replaced by a
    fresh MjData simulates the new one, as on a new simulation."""
    def model():  # the compiled step start: not with RK4
        stepped = translations_only(exported)
        stepped.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        return stepped

    fresh = press(ForwardSimulation(model(), contact), 100.0, 0.05)
    simulation = ForwardSimulation(model(), contact)
    press(simulation, 30.0, 0.01)
    simulation.data = mujoco.MjData(simulation.mj_model)
    again = press(simulation, 100.0, 0.05)
    assert np.array_equal(again.positions, fresh.positions)
    assert np.array_equal(again.contact_force, fresh.contact_force)


def test_callback_is_exclusive_and_removed_after_errors(exported, contact):
    model = translations_only(exported)
    # MuJoCo's compiler runs the callback on models Python has no wrapper of, which fails:
    # compile before installing (the reason the callback lives only inside `run`)
    other = mujoco.MjModel.from_xml_path(str(exported["mjcf"]))
    data = mujoco.MjData(other)
    with ContactForce(model, contact):
        with pytest.raises(SolverError, match="already installed"):
            with ContactForce(model, contact):
                pass
        assert mujoco.get_mjcb_passive() is not None
        with pytest.raises(ValueError):
            mujoco.MjModel.from_xml_path(str(exported["mjcf"]))
        mujoco.mj_forward(other, data)  # another model stepping meanwhile is left alone
        assert np.all(data.qfrc_passive == 0.0)
    assert mujoco.get_mjcb_passive() is None
    mujoco.MjModel.from_xml_path(str(exported["mjcf"]))  # compiling works again

    class Failing:
        def tensions(self, time, mj_model, data):
            raise RuntimeError("controller failed")

    simulation = ForwardSimulation(model, contact, controller=Failing())
    simulation.reset()
    with pytest.raises(RuntimeError, match="controller failed"):
        simulation.run(0.01)
    assert mujoco.get_mjcb_passive() is None


def test_contact_wrench_reaches_the_gh_joints_only(exported, contact):
    """qfrc_passive from the callback: on the slides the force's glenoid components, on the GH
    hinges the moment about the head centre along their axes, nothing on the girdle."""
    model = mujoco.MjModel.from_xml_path(str(exported["gh6"]))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(5)
    data.qpos[:] = rng.uniform(-0.3, 0.3, model.nq)
    force_model = ContactForce(model, contact)
    data.qpos[force_model.slide_qpos] = [1e-3, -0.5e-3, 0.6e-3]
    data.qvel[:] = rng.normal(scale=0.5, size=model.nv)
    with force_model:
        mujoco.mj_forward(model, data)
    result = force_model.last
    assert result.elements > 0
    assert np.allclose(data.qfrc_passive[force_model.slide_dof], result.force, rtol=1e-12)
    axes = data.xmat[force_model.scapula].reshape(3, 3) @ force_model.glenoid_axes
    hinge_torque = data.xaxis[force_model.hinges] @ (axes @ result.moment)
    assert np.allclose(data.qfrc_passive[force_model.hinge_dof], hinge_torque, rtol=1e-10,
                       atol=1e-12)
    girdle = [model.joint(n).dofadr[0] for n in COORDINATES[:6]]
    assert np.allclose(data.qfrc_passive[girdle], 0.0, atol=1e-9)


def test_glenoid_state_kinematics_by_finite_differences(exported, contact):
    """Humerus rotation and angular velocity relative to the glenoid from MuJoCo's joint axes
    against the rotation change over a small time step."""
    model = mujoco.MjModel.from_xml_path(str(exported["gh6"]))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(11)
    data.qpos[:] = rng.uniform(-0.5, 0.5, model.nq) * 0.01
    data.qpos[[model.joint(n).qposadr[0] for n in COORDINATES]] = rng.uniform(-0.6, 0.6, 11)
    data.qvel[:] = rng.normal(size=model.nv)
    force_model = ContactForce(model, contact)
    mujoco.mj_kinematics(model, data)
    translation, rotation, velocity, omega = force_model.glenoid_state(data)
    h = 1e-7
    mujoco.mj_integratePos(model, data.qpos, data.qvel, h)
    mujoco.mj_kinematics(model, data)
    later_translation, later_rotation, _, _ = force_model.glenoid_state(data)
    assert np.allclose((later_translation - translation) / h, velocity, rtol=1e-6)
    turned = Rotation.from_matrix(later_rotation @ rotation.T).as_rotvec() / h
    assert np.allclose(turned, omega, rtol=1e-5, atol=1e-6)


def smooth_motion(duration: float) -> PrescribedMotion:
    """Girdle, GH elevation and elbow flexion rising smoothly from rest."""
    time = np.linspace(0.0, duration, 11)
    rise = np.sin(0.5 * np.pi * time / duration) ** 2
    q = np.zeros((time.size, len(COORDINATES)))
    for name, degrees in (("sc_elevation", 3.0), ("ac_upward_rotation", 5.0),
                          ("gh_elevation", 30.0), ("elbow_flexion", 45.0)):
        q[:, COORDINATES.index(name)] = np.radians(degrees) * rise
    return PrescribedMotion(time, q, COORDINATES)


def test_prescribed_rest_posture_gives_the_welded_dynamics(exported, contact):
    """Rotations held by computed torque leave the translations exactly the dynamics of the
    model with the rotations welded (gravity on, 150 N pressing the head in)."""
    runs = []
    for model, motion in ((mujoco.MjModel.from_xml_path(str(exported["gh6"])),
                           PrescribedMotion.hold(COORDINATES, np.zeros(11), 0.2)),
                          (welded_model(exported["gh6"]), None)):
        simulation = ForwardSimulation(model, contact, motion)
        simulation.reset(translation=(0.0, 0.0, -0.2e-3))
        axes = glenoid_axes_in_world(simulation)
        simulation.data.xfrc_applied[simulation.contact_force.humerus, :3] = 150.0 * axes[:, 2]
        runs.append(simulation.run(0.2, record_every=10))
    held, welded = runs
    assert np.abs(held.tracking_error).max() < 1e-12
    assert np.allclose(held.gh_translation, welded.gh_translation, rtol=0, atol=1e-12)
    assert np.abs(held.gh_translation[-1]).max() > 1e-4  # the head did move (gravity)


def test_prescribed_motion_is_tracked_with_free_translations(exported, contact):
    model = mujoco.MjModel.from_xml_path(str(exported["gh6"]))
    simulation = ForwardSimulation(model, contact, smooth_motion(0.3))
    simulation.reset()
    axes = glenoid_axes_in_world(simulation)
    simulation.data.xfrc_applied[simulation.contact_force.humerus, :3] = 200.0 * axes[:, 2]
    result = simulation.run(0.3, record_every=20)
    assert np.abs(result.tracking_error).max() < 1e-6  # [rad]
    assert result.joint("gh_elevation")[-1] == pytest.approx(np.radians(30.0), abs=1e-6)
    # the head stays seated: sub-millimetre translations, a contact force near the load
    assert np.abs(result.gh_translation).max() < 1.5e-3
    assert 150.0 < np.linalg.norm(result.contact_force[-1]) < 250.0


def test_controller_tensions_act_on_the_head(exported, contact):
    """A constant supraspinatus pull plus a compressive load settle where the contact balances
    both, as MuJoCo's tendon forces on the translations give them."""
    model = translations_only(exported)
    pulled = [i for i in range(model.nu) if model.actuator(i).name.startswith("supraspinatus")]

    class Supraspinatus:
        def tensions(self, time, mj_model, data):
            ctrl = np.zeros(mj_model.nu)
            ctrl[pulled] = 20.0
            return ctrl

    simulation = ForwardSimulation(model, contact, controller=Supraspinatus())
    result = press(simulation, 100.0, duration=0.4)
    data = simulation.data
    mujoco.mj_forward(model, data)
    muscle = data.qfrc_actuator[simulation.contact_force.slide_dof]
    assert np.linalg.norm(muscle) > 10.0
    assert np.allclose(result.contact_force[-1], -(muscle + [0.0, 0.0, 100.0]), atol=0.05)


def test_errors_name_what_is_wrong(exported, contact):
    plain = mujoco.MjModel.from_xml_path(str(exported["mjcf"]))
    with pytest.raises(InvalidParameterError, match="gh_tx"):
        ForwardSimulation(plain, contact)
    gh6 = mujoco.MjModel.from_xml_path(str(exported["gh6"]))
    with pytest.raises(InvalidParameterError, match="no joint 'elbow'"):
        ForwardSimulation(gh6, contact, PrescribedMotion.hold(["elbow"], [0.0], 1.0))
    with pytest.raises(InvalidParameterError, match="translations"):
        PrescribedMotion.hold(["gh_tx"], [0.0], 1.0)
    with pytest.raises(InvalidParameterError, match="shape"):
        PrescribedMotion(np.array([0.0, 1.0]), np.zeros((3, 1)), ("elbow_flexion",))
    gh6.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    with pytest.raises(InvalidParameterError, match="RK4"):
        ForwardSimulation(gh6, contact, PrescribedMotion.hold(["elbow_flexion"], [0.0], 1.0))
    gh6.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    simulation = ForwardSimulation(gh6, contact,
                                   PrescribedMotion.hold(["elbow_flexion"], [0.0], 0.01))
    simulation.reset()
    with pytest.raises(InvalidParameterError, match="outside the prescribed motion"):
        simulation.run(0.05)

    class Short:
        def tensions(self, time, mj_model, data):
            return np.zeros(3)

    simulation = ForwardSimulation(gh6, contact, controller=Short())
    simulation.reset()
    with pytest.raises(InvalidParameterError, match=f"need {gh6.nu} finite tensions"):
        simulation.run(0.01)
    assert mujoco.get_mjcb_passive() is None


def test_prescribed_motion_from_a_preset_and_a_storage(generic_model):
    from shoulder_mj.kinematics.rhythm import preset_motion
    from shoulder_mj.model.skeleton import Skeleton
    from shoulder_mj.io.storage import Storage

    preset = preset_motion("scapular-abduction", duration=3.0, samples=61,
                           skeleton=Skeleton(generic_model))
    motion = PrescribedMotion.from_motion(preset)
    for i in (0, 17, 40):
        q, qd, _ = motion.sample(preset.time[i])
        assert np.allclose(q, preset.q[i], atol=1e-12)  # interpolating spline
        assert np.allclose(qd, preset.qdot[i], atol=2e-3)  # its derivative vs the exact rates
    columns = ("time", "elbow_flexion")
    stored = Storage(columns, np.column_stack([preset.time, np.degrees(preset.q[:, 9])]),
                     in_degrees=True, name="elbow")
    elbow = PrescribedMotion.from_storage(stored, ["elbow_flexion"])
    assert np.allclose(elbow.positions[:, 0], preset.q[:, 9])
    with pytest.raises(InvalidParameterError, match="unknown coordinates elbow"):
        PrescribedMotion.from_motion(preset, ["elbow"])


def sideways_bounce(exported, contact: HumeralHeadContact):
    """The drop with the labrum and the capsule, thrown harder sideways: the patch runs past
    the bony fossa rim onto the labrum and the capsule strings tighten."""
    return drop(exported, contact, (0.15, 0.08, 0.05))


def test_labrum_and_capsule_conserve_energy(exported, generic_model):
    """The sideways bounce undamped: the mechanical energy (kinetic, gravity, layer and
    capsule) stays put: no gain without input."""
    contact = HumeralHeadContact(generic_model.glenoid, ContactParameters(
        damping=0.0, capsule=CapsuleParameters(damping=0.0)))
    result = sideways_bounce(exported, contact)
    fossa = np.linalg.norm(result.center_of_pressure[:, :2] / contact.fossa_radii, axis=1)
    assert np.nanmax(fossa) > 1.0  # on the labrum
    assert np.abs(result.capsule_force).max() > 1.0  # the capsule pulled
    exchanged = np.ptp(result.mechanical_energy - result.elastic_energy)
    drift = np.abs(result.mechanical_energy - result.mechanical_energy[0]).max()
    assert drift < 5e-4 * exchanged  # measured 1.1e-4 (RK4, 0.5 ms)
    assert exchanged > 0.05


def test_labrum_and_capsule_damping_never_create_energy(exported, generic_model):
    """The sideways bounce with the default layer and capsule damping: the mechanical energy
    never rises, and what it loses is the reported dissipation (layer and capsule strings)."""
    contact = HumeralHeadContact(generic_model.glenoid, ContactParameters())
    result = sideways_bounce(exported, contact)
    layer_only = sideways_bounce(exported, HumeralHeadContact(
        generic_model.glenoid, ContactParameters(capsule=CapsuleParameters(damping=0.0))))
    energy = result.mechanical_energy - result.mechanical_energy[0]
    assert np.all(result.dissipation >= 0.0)
    assert np.diff(energy).max() < 1e-6 * np.abs(energy).max()  # never increases
    dissipated = np.sum(0.5 * (result.dissipation[1:] + result.dissipation[:-1])
                        * np.diff(result.time))
    assert -energy[-1] == pytest.approx(dissipated, rel=1e-2)  # E(0) - E(t) = ∫ dissipation
    # the strings' damping takes its share on top of the layer's
    assert -energy[-1] > -(layer_only.mechanical_energy[-1] - layer_only.mechanical_energy[0])


def test_released_arm_with_inactive_muscles_loses_energy(exported, generic_model):
    """The six-DOF GH joint free (girdle and elbow welded), every muscle off, the arm let go at
    57° elevation with the default layer, labrum and capsule (joint limits off, as in the
    scenario): it swings down, the capsule catches the head (60-70 N), and the mechanical energy
    only falls, by what the layer's and the strings' damping report (no gain without input)."""
    model = welded_model(exported["gh6"], (*GH_TRANSLATIONS, *GH_ROTATIONS))
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.timestep = 5e-4
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
    simulation = ForwardSimulation(model, HumeralHeadContact(generic_model.glenoid))
    simulation.reset()
    simulation.data.qpos[model.joint("gh_elevation").qposadr[0]] = 1.0
    result = simulation.run(0.5)
    assert np.all(result.tensions == 0.0)
    assert np.linalg.norm(result.capsule_force, axis=1).max() > 20.0  # the strings caught it
    energy = result.mechanical_energy - result.mechanical_energy[0]
    dissipated = np.concatenate([[0.0], np.cumsum(0.5 * (result.dissipation[1:]
                                                         + result.dissipation[:-1])
                                                  * np.diff(result.time))])
    assert -energy[-1] > 0.01  # measured 30 mJ
    assert -energy[-1] == pytest.approx(dissipated[-1], rel=1e-2)  # measured 0.07 %
    # no step gains more than RK4's error at the strings' catch (measured 6e-6 J, 2e-4 of the
    # loss), and E(t) + ∫ D stays at E(0) within the trapezoid rule's error on the sampled
    # dissipation (measured 4.5e-5 J, 1.5e-3 of the loss)
    assert np.diff(energy).max() < 5e-4 * -energy[-1]
    assert (energy + dissipated).max() < 5e-3 * -energy[-1]
