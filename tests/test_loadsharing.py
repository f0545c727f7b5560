"""Load sharing (SPEC §2): SLS/EALS QPs against closed forms, KKT conditions, a duality-gap
certificate, the GH joint reaction against MuJoCo's six-DOF GH model, Newton–Euler moment balance,
the stability cone, EALS bounds and its smallest ε against a linear program, sensitivities
against finite differences, infeasible frames and bad input."""

from __future__ import annotations

import dataclasses
import json

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import linprog

from shoulder_mj.errors import InputFileError, InvalidParameterError, ModelDataError, SolverError
from shoulder_mj.forward.forward_dynamics import package_dynamics
from shoulder_mj.dynamics.joint_reaction import (ArmStringForces, StabilityCone, glenoid_axes,
                                                 glenoid_intersection)
from shoulder_mj.dynamics.loadsharing import (EPSILON_MARGIN, MULTIPLIER_WEIGHT, ActiveSet, FrameQP,
                                              LoadSharing, QPSolver, TendonForces,
                                              emg_tendon_forces, group_of, string_lengths)
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.names import COORDINATES, EMG_MUSCLES
from shoulder_mj.dynamics.inverse_dynamics import InverseDynamics
from shoulder_mj.io.storage import read_storage
from shoulder_mj.model.skeleton import Skeleton
from tests.conftest import duality_gap

ELEVATION = COORDINATES.index("gh_elevation")


def elevation_motion(n: int = 13, stop_deg: float = 120.0, duration: float = 3.0):
    """GH elevation 0 → stop in the 30° plane, girdle at rest (feasible), quintic in time with
    analytic q̇ and q̈."""
    time = np.linspace(0.0, duration, n)
    s = time / duration
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    rate = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    curvature = (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    q, qdot, qddot = np.zeros((n, 11)), np.zeros((n, 11)), np.zeros((n, 11))
    span = np.radians(stop_deg)
    q[:, ELEVATION], qdot[:, ELEVATION], qddot[:, ELEVATION] = (span * shape, span * rate,
                                                                span * curvature)
    q[:, COORDINATES.index("gh_plane_of_elevation")] = np.radians(30.0)
    return time, q, qdot, qddot


@pytest.fixture(scope="module")
def paths(exported):
    return MusclePaths.from_file(exported["mjcf"])


@pytest.fixture(scope="module")
def sharing(generic_model, paths):
    return LoadSharing(generic_model, paths, hand_load_kg=2.0)


@pytest.fixture(scope="module")
def motion():
    return elevation_motion()


@pytest.fixture(scope="module")
def sls(sharing, motion):
    return sharing.sls(*motion)


@pytest.fixture(scope="module")
def mechanics(sharing, motion):
    return sharing.mechanics(*motion)


def solution(result, i: int) -> np.ndarray:
    return np.concatenate([result.forces[i], result.multipliers[i], result.stop_reactions[i]])


def test_equilibrium_holds_at_every_frame(sls, sharing, mechanics):
    assert sls.status == ("solved",) * len(sls.time)
    assert sls.residual.max() <= 1e-6
    for i in range(len(sls.time)):  # recomputed, relative to ‖τ_ID‖∞
        tau = mechanics.dynamics.torques[i]
        applied = (mechanics.moment_arms[i] @ sls.forces[i]
                   + mechanics.constraint_jacobian[i].T @ sls.multipliers[i]
                   + sharing.stop_directions @ sls.stop_reactions[i])
        assert np.abs(applied - tau).max() <= 1e-6 * max(np.abs(tau).max(), 1.0)
    assert np.all(sls.forces >= 0.0)
    assert np.all(sls.forces <= sharing.max_force * mechanics.strength * (1 + 1e-12))
    assert np.all(sls.multipliers >= 0.0) and np.all(sls.stop_reactions >= 0.0)


def test_active_set_trials_give_proxsuite_solutions(generic_model, paths, motion, sls):
    """Frames certified from the previous active set = ProxSuite at every frame."""
    direct = LoadSharing(generic_model, paths, hand_load_kg=2.0, active_set_updates=0)
    reference = direct.sls(*motion)
    np.testing.assert_allclose(sls.forces, reference.forces, atol=1e-9)
    np.testing.assert_allclose(sls.joint_reaction, reference.joint_reaction, atol=1e-9)


def two_muscle_qp(torque, arms, pcsa, max_force) -> FrameQP:
    """One joint (row 0 of 11), two muscles: min Σ (f/PCSA)² s.t. r·f = τ, 0 ≤ f ≤ F_max."""
    equality = np.zeros((11, 2))
    equality[0] = arms
    torques = np.zeros(11)
    torques[0] = torque
    return FrameQP(np.asarray(pcsa, float) ** -2, equality, torques, np.zeros((0, 2)),
                   np.zeros(0), np.zeros(2), np.asarray(max_force, float), np.zeros((3, 2)),
                   np.zeros(3))


@pytest.mark.parametrize("max_force, expected", [
    # unbounded: f = τ PCSA² r / Σ PCSA² r² = 10 (4·0.02, 9·0.03) / (16·4e-4 + 81·9e-4)
    ((1e3, 1e3), 10.0 * np.array([4 * 0.02, 9 * 0.03]) / (4 * 4e-4 + 9 * 9e-4)),
    # the second muscle saturates at 200 N; the first carries the rest (10 - 0.03·200) / 0.02
    ((1e3, 200.0), np.array([200.0, 200.0])),
])
def test_two_muscle_one_joint_closed_form(max_force, expected):
    p = two_muscle_qp(10.0, [0.02, 0.03], [2.0, 3.0], max_force)
    x, status, active = QPSolver(2, 11, 0).solve(p)
    assert status == "solved"
    np.testing.assert_allclose(x, expected, rtol=1e-6)
    np.testing.assert_allclose(p.polished(x, active), expected, rtol=1e-12)


def test_active_set_certificate_requires_equilibrium():
    """Two nearly parallel equilibrium rows with torques they cannot both meet: the KKT point of
    the truncated least-squares step has equilibrium residual 5e-4, which the certificate
    accepted before issue 10; it now applies EQUILIBRIUM_TOLERANCE (1e-6) like every frame."""
    p = two_muscle_qp(10.0, [0.02, 0.03], [2.0, 3.0], (1e3, 1e3))
    free = ActiveSet(np.zeros(2, bool), np.zeros(2, bool), np.zeros(0, bool))
    assert p.equilibrium_residual(p.certified(free, 5)) <= 1e-12  # consistent: certified
    equality, torques = p.equality.copy(), p.torques.copy()
    equality[1], torques[1] = equality[0] * (1 + 1e-13), 10.01
    inconsistent = dataclasses.replace(p, equality=equality, torques=torques)
    assert inconsistent.equilibrium_residual(inconsistent._on_active_set(free)[0]) > 1e-4
    assert inconsistent.certified(free, 5) is None


def test_kkt_conditions_on_a_real_frame(sls, sharing, mechanics):
    """Stationarity, dual signs and complementarity of the returned solution, with multipliers
    recovered from x alone (not from ProxSuite)."""
    for i in (4, 8, 12):
        p = sharing.frame_qp(mechanics, i)
        x = solution(sls, i)
        active = p.active_set(x)
        rows = np.vstack([p.equality, p.cone[active.on_facet]])
        gradient = p.hessian * x
        free = ~active.on_bound
        nu = np.linalg.lstsq(rows[:, free].T, -gradient[free], rcond=None)[0]
        stationarity = gradient + rows.T @ nu  # = -(bound multipliers); 0 on free variables
        assert np.abs(stationarity[free]).max() <= 1e-8 * np.abs(gradient).max()
        facet_duals = nu[len(COORDINATES):]
        assert np.all(facet_duals >= -1e-8)  # ≤ constraints: non-negative multipliers
        assert np.all(stationarity[active.on_lower] >= -1e-8)  # pressed onto a lower bound
        assert np.all(stationarity[active.on_upper] <= 1e-8)
        slack = p.cone_upper - p.cone @ x  # complementarity: active facets are tight
        assert np.all(np.abs(slack[active.on_facet]) < 1e-8) and np.all(slack > -1e-9)
        assert active.on_lower.sum() > 0


def test_sls_optimum_has_a_zero_duality_gap(sls, sharing, mechanics):
    """A certificate that needs no second solver: multipliers recovered from x alone, clipped to
    their feasible signs, give a Lagrange dual value (a lower bound on every feasible cost of the
    convex QP) equal to the primal cost, so x is the global optimum (weak duality)."""
    for i in (4, 8, 12):
        p = sharing.frame_qp(mechanics, i)
        x = solution(sls, i)
        primal, gap = duality_gap(p, x)
        assert p.equilibrium_residual(x) < 1e-9
        assert np.all(x >= p.lower - 1e-9) and np.all(x <= p.upper + 1e-9)
        assert np.all(p.cone @ x <= p.cone_upper + 1e-9)
        assert gap == pytest.approx(0.0, abs=1e-7 * primal)


def test_multiplier_sign_is_an_outward_push(generic_model, sharing):
    """Jᵀλ with λ > 0 is the generalized force of the Cartesian push λ ∇Φ (outward) at TS and
    AI: Pinocchio's dynamics with that external force (τ(0) - τ(F) = J_pᵀ F) agree."""
    skeleton = sharing.skeleton
    q = np.random.default_rng(7).uniform(-0.3, 0.3, 11)
    jacobian = skeleton.constraint_jacobian(q)
    model, data = skeleton.pin_model, skeleton.pin_model.createData()
    qp, zero = skeleton.to_pinocchio(q), np.zeros(model.nv)
    pin.forwardKinematics(model, data, qp)
    free = pin.rnea(model, data, qp, zero, zero)
    scapula = model.getJointId("ac_protraction")
    points = skeleton.landmark_positions(q, ("TS", "AI"))
    for row, (code, ellipsoid) in enumerate((("TS", generic_model.ribcage_ts),
                                             ("AI", generic_model.ribcage_ai))):
        push = 2.0 * (points[code] - ellipsoid.center) / ellipsoid.semi_axes**2  # ∇Φ, outward
        assert push @ (points[code] - ellipsoid.center) > 0
        fext = pin.StdVec_Force()
        fext.extend([pin.Force.Zero() for _ in range(model.njoints)])
        lam = 3.0
        force = lam * push
        fext[scapula] = data.oMi[scapula].actInv(pin.Force(force, np.cross(points[code], force)))
        generalized = skeleton.from_pinocchio(free - pin.rnea(model, data, qp, zero, zero, fext))
        np.testing.assert_allclose(generalized, lam * jacobian[row], atol=1e-10)


def test_string_forces_on_the_arm_match_the_gh6_slide_jacobian(generic_model, paths, exported):
    """Net force per newton of tension from the path points = -∂L/∂t along MuJoCo's GH slide
    joints (the six-DOF GH export): a second derivation, through the tendon Jacobian."""
    gh6 = mujoco.MjModel.from_xml_path(str(exported["gh6"]))
    data = mujoco.MjData(gh6)
    forces = ArmStringForces(paths.mj_model)
    slides = [gh6.joint(n).dofadr[0] for n in ("gh_tx", "gh_ty", "gh_tz")]
    dense = np.zeros((gh6.ntendon, gh6.nv))
    for seed in range(3):
        q = np.random.default_rng(seed).uniform(-0.4, 0.4, 11)
        q[ELEVATION] = 0.9
        paths.moment_arms(q)
        per_tension = forces(paths.mj_data).force
        data.qpos[:] = 0.0
        data.qpos[[gh6.joint(c).qposadr[0] for c in COORDINATES]] = q
        mujoco.mj_kinematics(gh6, data)
        mujoco.mj_comPos(gh6, data)
        mujoco.mj_tendon(gh6, data)
        mujoco.mju_sparse2dense(dense, data.ten_J, gh6.ten_J_rownnz, gh6.ten_J_rowadr,
                                gh6.ten_J_colind)
        scapula = paths.mj_data.xmat[paths.mj_model.body("scapula").id].reshape(3, 3)
        axes = glenoid_axes(generic_model, scapula)
        strings = gh6.actuator_trnid[:, 0]  # the equality tendons carry no muscle force
        np.testing.assert_allclose(per_tension @ axes, -dense[np.ix_(strings, slides)], atol=1e-10)


def test_jrf_satisfies_the_arm_moment_balance_about_gh(sls, sharing, mechanics, paths):
    """Angular momentum balance of the arm about GH (the JRF passes through GH): the moments of
    the string forces at their path points equal the arm's dH/dt - M(gravity, load), to 1e-8."""
    for i in np.flatnonzero(sls.q[:, ELEVATION] > np.radians(10.0)):
        paths.moment_arms(sls.q[i])
        wrenches = sharing.arm_forces(paths.mj_data)
        gh = mechanics.dynamics.gh_position[i]
        muscle_moment = sls.forces[i] @ wrenches.moment_about(gh)
        needed = mechanics.dynamics.arm_moment[i]
        np.testing.assert_allclose(muscle_moment, needed, atol=1e-8 * np.abs(needed).max())


def test_jrf_matches_mujoco_six_dof_inverse_dynamics(generic_model, paths, exported, motion):
    """JRF in glenoid components = the generalized forces MuJoCo's inverse dynamics needs on the
    GH slide joints (gh6 export, translations held at 0) minus the strings' share."""
    sharing = LoadSharing(generic_model, paths)
    result = sharing.sls(*motion)
    # the rigid tree: no native equalities, springs, dampers (package_dynamics) or limits
    gh6 = package_dynamics(mujoco.MjModel.from_xml_path(str(exported["gh6"])))
    gh6.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
    data = mujoco.MjData(gh6)
    qpos = [gh6.joint(c).qposadr[0] for c in COORDINATES]
    dof = [gh6.joint(c).dofadr[0] for c in COORDINATES]
    slides = [gh6.joint(n).dofadr[0] for n in ("gh_tx", "gh_ty", "gh_tz")]
    dense = np.zeros((gh6.ntendon, gh6.nv))
    for i in (3, 9):
        data.qpos[:], data.qvel[:], data.qacc[:] = 0.0, 0.0, 0.0
        data.qpos[qpos], data.qvel[dof], data.qacc[dof] = (result.q[i], result.qdot[i],
                                                          result.qddot[i])
        mujoco.mj_inverse(gh6, data)
        mujoco.mju_sparse2dense(dense, data.ten_J, gh6.ten_J_rownnz, gh6.ten_J_rowadr,
                                gh6.ten_J_colind)
        strings = gh6.actuator_trnid[:, 0]
        expected = data.qfrc_inverse[slides] + dense[np.ix_(strings, slides)].T @ result.forces[i]
        np.testing.assert_allclose(result.joint_reaction_glenoid[i], expected, atol=1e-8)


def test_stability_cone_geometry(generic_model):
    cone = StabilityCone.of(generic_model, 16)
    gl = generic_model.glenoid
    a, b = gl.radius_inferior_superior, gl.radius_posterior_anterior
    assert cone.normals.shape == (16, 3)
    assert np.all(cone.normals @ -cone.apex > 0)  # the axis GH→GC is inside

    def direction(angle, scale):  # from GH to a point of the glenoid plane
        return np.array([scale * a * np.cos(angle), scale * b * np.sin(angle), 0.0]) - cone.apex

    vertices = 2 * np.pi * np.arange(16) / 16
    for angle in vertices:  # the edges through the rim points lie on two facets
        assert np.sort(np.abs(cone.normals @ direction(angle, 1.0)))[1] < 1e-15
    middle = vertices + np.pi / 16  # between vertices the polygon is cos(π/16) = 0.981 inside
    assert all(np.all(cone.normals @ direction(m, 0.97) > 0) for m in middle)
    assert all(np.any(cone.normals @ direction(m, 0.99) < 0) for m in middle)


def test_glenoid_intersection_and_stability_ratio(generic_model):
    gl = generic_model.glenoid
    cone = StabilityCone.of(generic_model)
    targets = np.array([[0.0, 0.0], [0.01, -0.005], [gl.radius_inferior_superior, 0.0]])
    jrf = -(np.column_stack([targets, np.zeros(3)]) - cone.apex)  # humerus pushed toward target
    where = glenoid_intersection(generic_model, 123.0 * jrf)
    np.testing.assert_allclose(where.foci, targets, atol=1e-15)
    expected = 1 - (targets[:, 0] / gl.radius_inferior_superior) ** 2 \
        - (targets[:, 1] / gl.radius_posterior_anterior) ** 2
    np.testing.assert_allclose(where.stability_ratio, expected, atol=1e-12)
    pulled = glenoid_intersection(generic_model, -jrf[:1])  # distraction: no intersection
    assert np.all(np.isnan(pulled.foci)) and np.isnan(pulled.stability_ratio[0])


def test_cone_facets_respected_and_needed(sls, sharing, generic_model, paths, motion, mechanics):
    for i in range(len(sls.time)):
        normals = sharing.cone.normals @ mechanics.glenoid_axes[i].T
        assert np.all(normals @ -sls.joint_reaction[i] >= -1e-6)
    assert np.all(sls.stability_ratio >= -1e-9)  # inscribed polygon: inside the ellipse
    free = LoadSharing(generic_model, paths, hand_load_kg=2.0, stability=False).sls(*motion)
    assert np.nanmin(free.stability_ratio) < -1.0 or np.any(np.isnan(free.stability_ratio))
    # the cone costs muscle stress: the constrained optimum's objective is never below the
    # free one's. (Its JRF need not be higher: at 0° the cone's muscles give 207.6 N against
    # the free 210.6 N since the rest posture of issue 11; the JRF is not the objective.)
    def objective(result):
        return (np.sum((result.forces / (sharing.pcsa * mechanics.strength)) ** 2, axis=1)
                + MULTIPLIER_WEIGHT * np.sum(result.multipliers ** 2, axis=1)
                + MULTIPLIER_WEIGHT * np.sum(result.stop_reactions ** 2, axis=1))
    assert np.all(objective(sls) >= objective(free) * (1 - 1e-9))
    assert np.any(objective(sls) > objective(free) * 1.01)  # and the cone is active


@pytest.fixture(scope="module")
def synthetic_emg(sls):
    """'Measured' tendon forces: 3 × the SLS forces of the EMG muscles' strings, so that
    ε = 2/3 is feasible at every frame (the SLS forces lie in [(1 - ε) 3f, (1 + ε) 3f])."""
    strings = tuple(s for s in sls.string_names if group_of(s) in EMG_MUSCLES)
    columns = [sls.string_names.index(s) for s in strings]
    return TendonForces(strings, 3.0 * sls.forces[:, columns])


@pytest.fixture(scope="module")
def eals(sharing, motion, synthetic_emg):
    return sharing.eals(*motion, synthetic_emg)


def test_eals_bounds_respected(eals, sharing, motion, synthetic_emg):
    epsilon = eals.epsilon
    assert 0.1 < epsilon <= 2 / 3
    columns = [eals.string_names.index(s) for s in synthetic_emg.strings]
    forces, measured = eals.forces[:, columns], synthetic_emg.forces
    assert np.all(forces >= (1 - epsilon) * measured - 1e-6)
    assert np.all(forces <= (1 + epsilon) * measured + 1e-6)
    assert eals.residual.max() <= 1e-6
    with pytest.raises(SolverError, match="infeasible"):  # a smaller ε fails somewhere
        sharing.eals(*motion, synthetic_emg, threshold(epsilon) - 1e-3)


def feasible_at(p: FrameQP, columns, measured, epsilon) -> bool:
    """Feasibility with the EMG bounds as variable bounds (HiGHS), ε fixed."""
    bounds = np.column_stack([p.lower, p.upper])
    bounds[columns, 0] = np.maximum(0.0, (1 - epsilon) * measured)
    bounds[columns, 1] = (1 + epsilon) * measured
    return linprog(np.zeros(p.hessian.size), A_ub=p.cone, b_ub=p.cone_upper, A_eq=p.equality,
                   b_eq=p.torques, bounds=bounds, method="highs").status == 0


def threshold(epsilon):
    """The LP's ε_t under minimal_epsilon's ε = ε_t + EPSILON_MARGIN (1 + ε_t)."""
    return (epsilon - EPSILON_MARGIN) / (1.0 + EPSILON_MARGIN)


def test_smallest_epsilon_is_the_feasibility_threshold(sharing, mechanics, synthetic_emg):
    smallest = sharing.minimal_epsilon(mechanics, synthetic_emg)
    assert np.all(np.isfinite(smallest)) and smallest.max() > 0.1
    columns = [sharing.string_names.index(s) for s in synthetic_emg.strings]
    for i in range(mechanics.frames):
        p = sharing.frame_qp(mechanics, i)
        measured = synthetic_emg.forces[i]
        assert feasible_at(p, columns, measured, threshold(smallest[i]))
        if threshold(smallest[i]) > 1e-4:
            assert not feasible_at(p, columns, measured, threshold(smallest[i]) - 1e-4)
        # the margin is a fraction of the upper bounds (1 + ε) F_T, not an absolute ε
        assert smallest[i] - threshold(smallest[i]) == pytest.approx(
            EPSILON_MARGIN * (1.0 + threshold(smallest[i])))


def test_eals_per_frame_epsilon(eals, sharing, motion, synthetic_emg):
    per_frame = sharing.eals(*motion, synthetic_emg, per_frame=True)
    assert per_frame.epsilon.shape == (len(motion[0]),)
    assert per_frame.epsilon.max() == pytest.approx(eals.epsilon)
    assert per_frame.epsilon.min() < eals.epsilon


def test_eals_takes_the_smallest_epsilon_above_five(sharing, motion, sls):
    """EMG forces a twentieth of the SLS forces: every frame needs ε > 5 (as real trials with
    envelopes at 1-3 % of their peak do, issue 24), and the smallest feasible ε solves them all
    (SPEC §2); a cap at 5 left them unsolved."""
    strings = tuple(s for s in sls.string_names if group_of(s) in EMG_MUSCLES)
    columns = [sls.string_names.index(s) for s in strings]
    faint = TendonForces(strings, sls.forces[:, columns] / 20.0)
    result = sharing.eals(*motion, faint)
    assert 5.0 < threshold(result.epsilon) <= 19.0
    assert not result.failures and result.residual.max() <= 1e-6


def test_eals_without_emg_is_sls(sharing, motion, sls):
    empty = sharing.eals(*motion, TendonForces((), np.zeros((len(motion[0]), 0))))
    assert empty.epsilon == 0.0
    np.testing.assert_array_equal(empty.forces, sls.forces)
    np.testing.assert_array_equal(empty.joint_reaction, sls.joint_reaction)


def test_sensitivity_matches_finite_differences(eals, sharing, motion, synthetic_emg):
    """Exact to first order while the active set holds: ΔF_T of 1e-4 % keeps it at every frame
    (0.01 % changed the last frame's active set once the elbow stop's reaction became a
    variable: 8 of its forces moved by 1.8 N)."""
    rng = np.random.default_rng(11)
    delta = 1e-6 * synthetic_emg.forces * rng.uniform(-1, 1, synthetic_emg.forces.shape)
    predicted = sharing.sensitivity(eals, synthetic_emg, delta)
    moved = sharing.eals(*motion, TendonForces(synthetic_emg.strings,
                                               synthetic_emg.forces + delta), eals.epsilon)
    np.testing.assert_allclose(predicted.forces, moved.forces - eals.forces, atol=1e-8)
    np.testing.assert_allclose(predicted.joint_reaction,
                               moved.joint_reaction - eals.joint_reaction, atol=1e-8)
    # the EMG matters: measured 1.83e-3 N since issue 11's muscle attachments and biceps elbow
    # wrap, 1.07e-2 before; 5 orders above the 1e-8 agreement asserted above
    assert np.abs(predicted.jrf).max() > 1e-3


def test_emg_tendon_forces_from_the_hill_model(generic_model, paths):
    """One Hill muscle per string with its group's parameters and a 1/n share of F_O."""
    from shoulder_mj.dynamics.musculotendon import HillMuscle

    time, q = elevation_motion(n=11, duration=1.0)[:2]
    lengths = string_lengths(paths, q)
    excitation = {"deltoid_acromial": np.full(time.size, 0.4), "brachialis": 0.2 + 0.1 * time}
    result = emg_tendon_forces(generic_model, time, paths.string_names, lengths, excitation)
    assert result.strings == tuple(s for s in paths.string_names
                                   if group_of(s) in ("deltoid_acromial", "brachialis"))
    deltoid_strings = sum(group_of(s) == "deltoid_acromial" for s in paths.string_names)
    assert deltoid_strings > 1
    for string, share in (("brachialis_1", 1), ("deltoid_acromial_2", deltoid_strings)):
        group = generic_model.muscles[group_of(string)]
        alone = HillMuscle(group.max_isometric_force / share, group.optimal_fiber_length,
                           group.max_contraction_velocity, group.tendon_slack_length,
                           group.pennation_at_optimal).simulate(
            time, excitation[group.name], lengths[:, paths.string_names.index(string)])
        np.testing.assert_allclose(result.forces[:, result.strings.index(string)],
                                   alone.tendon_force, rtol=1e-9)
        assert alone.tendon_force.max() > 1.0


def test_infeasible_frames_are_named_and_reserves_finish(generic_model, paths):
    time, q, qdot, qddot = elevation_motion(n=3, stop_deg=90.0)
    heavy = LoadSharing(generic_model, paths, hand_load_kg=60.0)
    with pytest.raises(SolverError, match=r"SLS failed at \d of 3 frames: frame \d \(t = .* s\)"
                                          ": infeasible: the muscles cannot carry") as caught:
        heavy.sls(time, q, qdot, qddot)
    partial = caught.value.result
    assert partial.failures and np.isnan(partial.forces[partial.failures[0][0]]).all()
    reserved = LoadSharing(generic_model, paths, hand_load_kg=60.0, reserves=True)
    result = reserved.sls(time, q, qdot, qddot)
    assert result.failures == []
    assert result.residual.max() <= 1e-6
    assert np.abs(result.reserves).max() > 1.0
    assert result.summary()["reserve_peak_nm"] == pytest.approx(np.abs(result.reserves).max())


def test_results_are_written(sls, tmp_path):
    files = sls.write(tmp_path)
    forces = read_storage(files["muscle_forces.sto"])
    assert forces.columns[:12] == ("time", *COORDINATES)
    assert f"{COORDINATES[0]}_speed" in forces.columns and "lambda_AI" in forces.columns
    np.testing.assert_array_equal(forces.column(sls.string_names[3]), sls.forces[:, 3])
    groups = read_storage(files["group_forces.sto"])
    np.testing.assert_allclose(groups.column("deltoid_acromial"),
                               sls.forces[:, [n.startswith("deltoid_acromial_")
                                              for n in sls.string_names]].sum(axis=1))
    joint = read_storage(files["joint_reaction.sto"])
    np.testing.assert_array_equal(joint.column("jrf_z"), sls.joint_reaction[:, 2])
    np.testing.assert_allclose(joint.column("jrf"), np.linalg.norm(sls.joint_reaction, axis=1))
    summary = json.loads(files["summary.json"].read_text())
    assert summary["method"] == "SLS" and summary["frames"] == len(sls.time)
    assert summary["jrf_peak_n"] == pytest.approx(sls.jrf.max())
    assert summary["jrf_peak_bw"] == pytest.approx(sls.jrf.max() / (85.5 * 9.81))
    assert summary["max_equilibrium_residual"] <= 1e-6
    for path in sls.plot(tmp_path).values():
        assert path.read_bytes()[:4] == b"\x89PNG"


def test_equilibrium_rechecks_from_muscle_forces_sto(sls, generic_model, paths, tmp_path):
    """Every generalized force of the equilibrium is in muscle_forces.sto (issue 23): from the
    file and the model alone, τ_ID + τ_passive = W f + Jᵀ λ + passive at every frame, the elbow
    resting on its 0° stop with 2 kg in the hand (without the passive column it does not)."""
    table = read_storage(sls.write(tmp_path)["muscle_forces.sto"])

    def columns(names):
        return np.column_stack([table.column(c) for c in names])

    q = columns(COORDINATES)
    stopped = [c for c in COORDINATES if f"passive_{c}" in table.columns]
    assert stopped == ["elbow_flexion", "forearm_pronation"]
    passive = np.zeros_like(q)
    passive[:, [COORDINATES.index(c) for c in stopped]] = columns(f"passive_{c}" for c in stopped)
    skeleton = Skeleton(generic_model)
    dynamics = InverseDynamics(skeleton, float(table.metadata["hand_load_kg"])).along(
        table.time, q, columns(f"{c}_speed" for c in COORDINATES),
        columns(f"{c}_accel" for c in COORDINATES))
    demand = dynamics.torques + dynamics.passive_torques
    supplied = np.array([paths.moment_arms(qi) @ f + skeleton.constraint_jacobian(qi).T @ lam
                         for qi, f, lam in zip(q, columns(paths.string_names),
                                               columns(("lambda_TS", "lambda_AI")))])
    scale = np.abs(demand).max(axis=1, keepdims=True)
    assert (np.abs(supplied + passive - demand) / scale).max() < 1e-6
    elbow = COORDINATES.index("elbow_flexion")
    assert np.abs(sls.stop_reactions).max() > 0.1  # the stop carries part of the elbow's load
    assert (np.abs(supplied - demand)[:, elbow] / scale[:, 0]).max() > 1e-2


def test_bad_input_is_named(generic_model, paths, sharing, motion, synthetic_emg):
    time, q, qdot, qddot = motion
    with pytest.raises(InvalidParameterError, match="EMG of unknown muscle.* deltoid_mid; known"):
        emg_tendon_forces(generic_model, time, paths.string_names,
                          string_lengths(paths, q), {"deltoid_mid": np.zeros(time.size)})
    with pytest.raises(InvalidParameterError, match="unknown strings deltoid_mid_1"):
        sharing.eals(*motion, TendonForces(("deltoid_mid_1",), np.zeros((time.size, 1))))
    with pytest.raises(InvalidParameterError, match="hand load must be a mass ≥ 0 kg"):
        LoadSharing(generic_model, paths, hand_load_kg=-2.0)
    with pytest.raises(InvalidParameterError, match=r"q has shape \(13, 11\); expected \(12, 11"):
        sharing.sls(time[:-1], q, qdot, qddot)
    with pytest.raises(InvalidParameterError, match=r"tendon forces have shape \(12, \d+\)"):
        sharing.eals(*motion, TendonForces(synthetic_emg.strings, synthetic_emg.forces[:-1]))
    with pytest.raises(InvalidParameterError, match="epsilon must be a number ≥ 0"):
        sharing.eals(*motion, synthetic_emg, -0.1)
    with pytest.raises(InvalidParameterError, match="active_set_updates must be an integer ≥ 0"):
        LoadSharing(generic_model, paths, active_set_updates=-1)
    moved = dataclasses.replace(generic_model, landmarks={
        **generic_model.landmarks, "GH": generic_model.landmarks["GH"] + 0.01})
    with pytest.raises(ModelDataError, match="the MJCF's landmark GH is at .* export this model"):
        LoadSharing(moved, paths)


def test_analyze_command(generic_model, tmp_path, capsys):
    """`analyze` (shoulder_mj.cli.loadsharing.register) on a motion file, SLS and EALS with
    ±1σ excitations; a bad excitation file is named."""
    import argparse

    from shoulder_mj.cli.loadsharing import register
    from shoulder_mj.kinematics.motion import Motion, write_motion
    from shoulder_mj.io.storage import Storage, write_storage

    motion = elevation_motion(n=6, stop_deg=90.0, duration=1.0)
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    motion_file = tmp_path / "motion.mot"
    write_motion(motion_file, Motion(*motion))
    args = parser.parse_args(["analyze", "--motion", str(motion_file), "--out",
                              str(tmp_path / "sls"), "--strings", "1", "--no-plots"])
    args.func(args)
    summary = json.loads((tmp_path / "sls" / "summary.json").read_text())
    assert summary["method"] == "SLS" and summary["solved_frames"] == len(motion[0])
    time = motion[0]
    excitations = tmp_path / "excitations.sto"
    write_storage(excitations, Storage(
        ("time", "deltoid_acromial", "deltoid_acromial_std"),
        np.column_stack([time, np.full(time.size, 0.1), np.full(time.size, 0.02)]), False,
        "excitations"))
    args = parser.parse_args(["analyze", "--motion", str(motion_file), "--out",
                              str(tmp_path / "eals"), "--strings", "1", "--no-plots",
                              "--method", "eals", "--emg", str(excitations)])
    args.func(args)
    assert "EALS: 6/6 frames solved" in capsys.readouterr().out
    bands = read_storage(tmp_path / "eals" / "sensitivity.sto")
    jrf = read_storage(tmp_path / "eals" / "joint_reaction.sto").column("jrf")
    assert np.abs(bands.column("jrf_plus") - jrf).max() > 1e-3  # the EMG bounds are active
    assert np.abs(bands.column("jrf_minus") - jrf).max() > 1e-3
    write_storage(excitations, Storage(("time", "deltoid_mid"),
                                       np.column_stack([time, np.zeros(time.size)]), False, "e"))
    with pytest.raises(InputFileError,  # named with its file, before anything is solved
                       match="excitations.sto: excitations of unknown muscle.* deltoid_mid"):
        args.func(args)
    write_storage(excitations, Storage(("time", "deltoid_acromial"),
                                       np.column_stack([time / 2, np.zeros(time.size)]), False,
                                       "e"))
    with pytest.raises(InputFileError, match="excitations cover 0..0.5 s but the motion runs"):
        args.func(args)
