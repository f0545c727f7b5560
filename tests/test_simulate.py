"""The forward-dynamics scenario (SPEC §6, thesis ch. 3): the ball joint's force against the
arm's Newton–Euler equations, the six-DOF contact force against the ball joint on the slow
abduction (the thesis: within 6 %), the output files, the hand load and the command line.
Windows of the 7.2 s abduction, 2500 head elements."""

import argparse
import dataclasses
import json

import mujoco
import numpy as np
import pytest

from shoulder_mj.cli import simulate as cli_simulate
from shoulder_mj.forward.contact import ContactParameters
from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.dynamics.inverse_dynamics import ARM_BODIES, hand_point
from shoulder_mj.dynamics.joint_reaction import ArmStringForces
from shoulder_mj.names import MUSCLE_GROUPS
from shoulder_mj.forward.simulate import (HHT_AXES, REPORT_DEG, ScenarioOptions, at_elevations,
                                          scenario_model, simulate, summarise, write_outputs)
from shoulder_mj.io.storage import read_storage

COARSE = ContactParameters(damping=1e6, elements=2500)
NEAR_90 = ScenarioOptions(window=(3.8, 4.4), contact=COARSE)  # 83°-105° elevation, no cone


@pytest.fixture(scope="module")
def near_90(generic_model):
    return simulate(NEAR_90, generic_model)


def test_contact_force_matches_the_ball_joint_near_90_degrees(near_90):
    """Thesis: the 3-DOF and 6-DOF forces differ by less than 6 % in the slow abduction.
    Measured in this window 3.2-3.4 %, the 3-DOF higher throughout (over the whole motion
    -1.3 to +4 %): the head sits 0.5-0.7 mm medial and off-centre in the six-DOF joint, which
    changes the strings' GH moment arms by 1 % (elevation) to 6 % (axial rotation) and the sum
    of tensions by 2 %; the head's own acceleration is worth 0.3 N rms (3.5 N at most)."""
    six, three = (np.linalg.norm(near_90[g].joint_force, axis=1) for g in ("6dof", "3dof"))
    assert np.array_equal(near_90["6dof"].result.time, near_90["3dof"].result.time)
    difference = (three - six) / six
    assert np.abs(difference).max() < 0.06
    assert difference.min() > 0.0  # systematic, not noise
    # measured 275.7-285.6 N without the cone since issue 11's muscle attachments (277.6-285.1
    # before them; 318 N and up with the cone, whose rotator-cuff compression adds load; issue
    # 16 took the cone out of the default)
    assert 260.0 < six.min() and six.max() < 320.0, (six.min(), six.max())


def test_six_dof_joint_reaction_is_the_contact_force(near_90):
    """mj_rnePostConstraint's cfrc_int of the humerus (what the slides transmit) against the
    cartilage's and capsule's forces rotated from the glenoid frame."""
    run = near_90["6dof"]
    contact = np.einsum("nij,nj->ni", run.glenoid_axes,
                        run.result.contact_force + run.result.capsule_force)
    assert run.joint_force == pytest.approx(contact, abs=1e-6)


def test_ball_joint_force_is_newton_euler_of_the_arm(generic_model):
    """3-DOF: the recorded joint force against m a_com - m g - Σ f_k u_k of humerus, ulna and
    radius, a_com by second differences of the arm's centre of mass over 1 ms samples and u_k
    the strings' net forces on the arm from their path points."""
    options = ScenarioOptions(gh="3dof", window=(2.0, 2.06), record_every=1)
    run = simulate(options, generic_model)["3dof"]
    m = scenario_model(generic_model, False)
    d = mujoco.MjData(m)
    arm = [m.body(b).id for b in ARM_BODIES]
    mass = m.body_mass[arm].sum()
    qpos = [m.joint(n).qposadr[0] for n in run.result.joint_names]
    centre, muscle = [], []
    strings = ArmStringForces(m)
    for positions, tensions in zip(run.result.positions, run.result.tensions):
        d.qpos[qpos] = positions
        mujoco.mj_forward(m, d)
        centre.append(m.body_mass[arm] @ d.xipos[arm] / mass)
        muscle.append(strings(d).force.T @ tensions)
    h = m.opt.timestep
    acceleration = np.diff(np.array(centre), 2, axis=0) / h**2
    newton_euler = mass * (acceleration - m.opt.gravity) - np.array(muscle)[1:-1]
    # the sample at t_k holds x_k; x_k+1 - 2 x_k + x_k-1 = h² a_k in semi-implicit Euler
    assert run.joint_force[1:-1] == pytest.approx(newton_euler, abs=2e-3)  # measured 1e-4 N
    # 138.2 N measured with the landmarks and rest posture of issue 11 (145 N before)
    assert np.linalg.norm(run.joint_force, axis=1).min() > 130.0


def test_outputs_and_summary(near_90, generic_model, tmp_path):
    summary = summarise(near_90, NEAR_90, generic_model)
    files = write_outputs(near_90, summary, tmp_path, generic_model, NEAR_90)
    hht = read_storage(files["hht"])
    assert hht.columns == ("time", *HHT_AXES) and not hht.in_degrees
    assert hht.data[:, 1:] == pytest.approx(near_90["6dof"].result.gh_translation)
    contact = read_storage(files["contact"])
    assert contact.columns == ("time", "force", "force_x", "force_y", "force_z", "area",
                               "max_pressure", "cop_inferior_superior", "cop_posterior_anterior",
                               "cop_lateral_medial", "max_strain", "capsule_force")
    assert contact.column("force") == pytest.approx(
        np.linalg.norm(contact.data[:, 2:5], axis=1), rel=1e-9)
    assert read_storage(files["contact_3dof"]).columns == ("time", "force", "force_x",
                                                           "force_y", "force_z")
    muscles = read_storage(files["muscle_forces"])
    assert len(muscles.columns) == 1 + 64 and muscles.columns[1] == "subclavius_1"
    assert np.all(muscles.column("subclavius_1") == 0.0)
    assert muscles.column("deltoid_acromial_1").max() > 50.0
    stored = json.loads(files["summary"].read_text())
    for key in ("real_time_factor", "tracking_error_max_rad", "difference_3dof_vs_6dof_percent"):
        assert key in stored
    six = stored["6dof"]
    assert set(six["hht_range_m"]) == set(HHT_AXES)
    assert six["joint_force_n"]["90"] == pytest.approx(
        np.interp(90.0, np.degrees(near_90["6dof"].elevation),
                  np.linalg.norm(near_90["6dof"].joint_force, axis=1)), rel=1e-9)
    assert six["joint_force_n"]["30"] is None  # outside the window
    assert six["max_pressure_pa"]["90"] > 5e5 and 0.1 < six["max_strain"]["90"] < 0.4
    assert abs(stored["difference_3dof_vs_6dof_percent"]["90"]) < 6.0
    for plot in ("hht_plot", "force_plot", "pressure_plot"):
        assert files[plot].stat().st_size > 10_000


def test_hand_load_is_a_point_mass_at_the_grip(generic_model):
    plain, loaded = (scenario_model(generic_model, True, load_kg=kg) for kg in (0.0, 2.5))
    humerus = plain.body("humerus").id
    assert loaded.body_subtreemass[humerus] - plain.body_subtreemass[humerus] == \
        pytest.approx(2.5)
    d = mujoco.MjData(loaded)
    mujoco.mj_kinematics(loaded, d)
    assert d.xipos[loaded.body("hand_load").id] == pytest.approx(hand_point(generic_model),
                                                                abs=1e-9)
    assert plain.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_LIMIT


def command(*argv):
    parser = argparse.ArgumentParser()
    cli_simulate.register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["simulate", *argv])
    args.func(args)


def test_command_writes_the_files(tmp_path, capsys):
    command("--gh", "3dof", "--window", "2.0", "2.1", "--out", str(tmp_path))
    printed = capsys.readouterr()
    assert printed.err == ""  # the progress bar is drawn on terminals only
    for name in ("contact.sto", "muscle_forces.sto", "summary.json", "contact_force.png",
                 "view.html", "report.html"):
        assert (tmp_path / name).exists() and str(tmp_path / name) in printed.out
    assert not (tmp_path / "hht.sto").exists()  # no translations in the ball joint


def test_no_plots_writes_no_figure_or_page(tmp_path, capsys):
    command("--gh", "6dof", "--window", "2.0", "2.05", "--no-plots", "--out", str(tmp_path))
    printed = capsys.readouterr().out
    for name in ("hht.sto", "contact.sto", "muscle_forces.sto", "summary.json"):
        assert (tmp_path / name).exists() and str(tmp_path / name) in printed
    assert not list(tmp_path.glob("*.png")) and not list(tmp_path.glob("*.html"))


@pytest.mark.parametrize("argv, error", [  # refused by the parser (cli_common.number)
    (("--strings", "0"), "argument --strings: '0': need a finite number in 1..20"),
    (("--duration", "-1"), "argument --duration: '-1': need a finite number > 0"),
    (("--load-kg", "-2"), "argument --load-kg: '-2': need a finite number >= 0"),
    (("--elements", "10"), "argument --elements: '10': need a finite number >= 100"),
])
def test_bad_options_are_named(tmp_path, argv, error, capsys):
    with pytest.raises(SystemExit):
        command(*argv, "--out", str(tmp_path))
    assert error in capsys.readouterr().err


def test_a_window_ending_before_it_starts_is_named(tmp_path):
    with pytest.raises(InvalidParameterError, match="window"):
        command("--window", "3", "2", "--out", str(tmp_path))


def test_unknown_choices_are_refused_by_the_parser(tmp_path, capsys):
    for argv in (("--gh", "9dof"), ("--motion", "swimming")):
        with pytest.raises(SystemExit):
            command(*argv, "--out", str(tmp_path))
        assert "invalid choice" in capsys.readouterr().err
    with pytest.raises(InvalidParameterError, match="unknown GH model"):
        ScenarioOptions(gh="9dof")
    with pytest.raises(InvalidParameterError, match="distinct known muscle groups"):
        simulate(ScenarioOptions(gh="3dof", window=(2.0, 2.01), muscles=("deltoid",)))
    assert "deltoid_acromial" in MUSCLE_GROUPS


@pytest.fixture(scope="module")
def abduction(generic_model):
    """The whole 7.2 s scenario, six-DOF and 3-DOF, no stability cone (the default)."""
    options = ScenarioOptions(contact=COARSE)
    assert options.stability_margin is None and options.gh == "both"
    return simulate(options, generic_model)


def test_head_stays_within_the_labrum_without_the_cone(abduction, generic_model):
    """The labrum and the capsule alone keep the head in the socket over the whole abduction:
    the centre of pressure stays where the layer is full (inside 0.9 of the socket radii;
    measured 0.76) and even inside the bony fossa (measured 0.97: at 20°-40° elevation the
    acromial deltoid and subscapularis shear the head 2.1 mm posteriorly, a joint load tilted
    22° from the glenoid normal, and it rests on the posterior labrum), the head centre within
    2.3 mm of its reference (measured), the patch partly on the labrum (beyond the bony fossa
    rim: 28-50 % of the pressure at 30-120°). The 3-DOF and six-DOF forces agree within the
    thesis's 6 % at 30-150°."""
    from shoulder_mj.forward.contact import HumeralHeadContact

    run = abduction["6dof"]
    r = run.result
    assert r.time[-1] == pytest.approx(7.2) and np.degrees(run.elevation.max()) > 149.0
    contact = HumeralHeadContact(generic_model.glenoid, COARSE)
    socket = np.linalg.norm(r.center_of_pressure[:, :2] / contact.socket_radii, axis=1)
    fossa = np.linalg.norm(r.center_of_pressure[:, :2] / contact.fossa_radii, axis=1)
    assert socket.max() < 1.0 - contact.parameters.rim_width  # never off the full layer
    assert fossa.max() < 1.0
    assert np.all(r.contact_area > 0) and r.max_strain.max() < 0.5
    assert np.linalg.norm(r.gh_translation, axis=1).max() < 3e-3
    for degrees in (30.0, 60.0, 90.0):
        points, pressure = run.pressure_maps[degrees]
        on_labrum = np.linalg.norm(points / contact.fossa_radii, axis=1) > 1.0
        assert pressure[on_labrum].sum() > 0.2 * pressure.sum()
    six, three = (np.linalg.norm(abduction[g].joint_force, axis=1) for g in ("6dof", "3dof"))
    difference = (three - six) / six
    for degrees, value in at_elevations(abduction["6dof"], difference, REPORT_DEG).items():
        assert abs(value) < 0.06, degrees  # measured -3.2/+2.0/+0.5/+1.0/+0.6 % at 30-150°
    # -6.5 % at most, at 11° elevation: the head sits 1-2 mm posterior there, on the
    # posterior labrum, and the strings' moment arms about it differ from the ball joint's
    assert np.abs(difference[six > 100.0]).max() < 0.07


def test_the_capsule_damping_is_what_keeps_the_head(generic_model):
    """The cause the capsule's damping answers (forward/capsule.py): with elastic strings the head's
    sliding on the posterior labrum against the anterior strings grows into a 40 Hz
    oscillation of ±2.5 mm with the tension QP in phase, and the run is lost at 2.62 s; with
    them the same abduction runs through (test above)."""
    from shoulder_mj.forward.capsule import CapsuleParameters
    from shoulder_mj.errors import SolverError

    elastic = dataclasses.replace(COARSE, capsule=CapsuleParameters(damping=0.0))
    with pytest.raises(SolverError) as lost:
        simulate(ScenarioOptions(gh="6dof", contact=elastic, window=(0.0, 3.0)), generic_model)
    assert 2.3 < lost.value.partial.time[-1] < 3.0


def test_scenario_runs_are_deterministic(abduction, generic_model):
    """The six-DOF run again from scratch: every recorded series the same to 1e-6 of its
    largest value (or absolute below 1). Not always bit for bit: ProxSuite's AVX2 build rounds
    a run's first solve differently (1 ulp) depending on where its workspace lands in memory,
    which the warm-started solves carry on. Measured over six 7.2 s runs in one process (each
    either identical to the first or not): tensions 2.8e-7, head velocities 2.8e-8, contact
    force 2.0e-9, positions 2.5e-10, head translation 2.7e-11 of their largest values."""
    again = simulate(ScenarioOptions(gh="6dof", contact=COARSE), generic_model)["6dof"].result
    first = abduction["6dof"].result
    for name in ("time", "positions", "velocities", "gh_translation", "contact_force",
                 "capsule_force", "tensions", "mechanical_energy", "dissipation"):
        value, reference = getattr(again, name), getattr(first, name)
        assert value.shape == reference.shape, name
        assert np.abs(value - reference).max() <= 1e-6 * max(1.0, np.abs(reference).max()), name


def test_the_forked_3dof_run_equals_the_run_in_this_process(near_90, generic_model,
                                                              monkeypatch):
    """With both models on a machine with a second core, the 3-DOF run goes on in a forked
    process; the same runs in this process (no spare core) give the same series (to the
    determinism test's 1e-6, ProxSuite's round-off) and the same order of runs."""
    from shoulder_mj.forward import simulate as scenario

    if not scenario.spare_core():
        pytest.skip("one core: the runs are not forked")
    monkeypatch.setattr(scenario, "spare_core", lambda: False)
    here = simulate(NEAR_90, generic_model)
    assert list(here) == list(near_90) == ["6dof", "3dof"]
    for gh in here:
        for name in ("time", "positions", "tensions", "joint_reaction"):
            value, reference = getattr(here[gh].result, name), getattr(near_90[gh].result, name)
            assert value.shape == reference.shape, (gh, name)
            assert np.abs(value - reference).max() <= 1e-6 * max(1.0, np.abs(reference).max())
