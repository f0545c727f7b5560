"""Tests of dynamics.musculotendon against published values, finite differences, analytic
solutions of Eq 5.1, the equations themselves (Eq 5.4, 5.6, 5.8) and the Fig 5.3 benchmark."""

import numpy as np
import pytest

from shoulder_mj.dynamics import musculotendon as mt
from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.dynamics.musculotendon import HillMuscle

# Fig 5.3 benchmark (SPEC §5): F_O = 1 N, l_MO = 2 cm, v_MO = 11 cm/s, alpha_O = 30°, l_TS = 10 cm.
BENCH = dict(max_isometric_force=1.0, optimal_fiber_length=0.02, max_contraction_velocity=0.11,
             tendon_slack_length=0.10, pennation_at_optimal=np.radians(30.0))
# Rat soleus (SPEC §5, thesis 5.3).
RAT = dict(max_isometric_force=1.79, optimal_fiber_length=0.0171, max_contraction_velocity=0.06,
           tendon_slack_length=0.0171, pennation_at_optimal=np.radians(6.59),
           activation_time=0.0222, deactivation_time=0.040)


def bench_mt_length(t):
    """l_MT(t) = l_TS + l_MO cos(alpha_O) + l_MO sin(2 pi t) [m]."""
    return 0.10 + 0.02 * np.cos(np.radians(30.0)) + 0.02 * np.sin(2.0 * np.pi * t)


def central_difference(function, x, h=1e-6):
    return (function(x + h) - function(x - h)) / (2.0 * h)


# --- curves ----------------------------------------------------------------------------------

def test_curves_take_their_published_values():
    # De Groote et al. 2016: f_L peaks at ~1 at optimal length, f_V(-1) = 0, f_V(0) = 1,
    # f_V(1) = 1.794, f_P(0.2) = 0, f_P(1.6) = 1 (reference/muscle_curves.md).
    assert mt.active_force_length(1.0) == pytest.approx(1.0, abs=1e-4)
    grid = np.linspace(0.4, 1.8, 1401)
    assert grid[np.argmax(mt.active_force_length(grid))] == pytest.approx(1.0, abs=0.02)
    assert mt.force_velocity([-1.0, 0.0, 1.0]) == pytest.approx([0.0, 1.0, 1.794], abs=1e-3)
    assert mt.passive_force_length([0.2, 1.6]) == pytest.approx([0.0, 1.0], abs=1e-12)
    # Tendon: ~0 at and below slack, 1 at 4 % strain (SPEC §5).
    assert mt.tendon_force_length(1.0) == pytest.approx(np.log(2.0) / 100.0)
    assert np.all(mt.tendon_force_length(np.linspace(0.5, 0.98, 50)) < 1e-7)
    assert mt.tendon_force_length(1.0 + mt.TENDON_STRAIN_AT_MAX_FORCE) == pytest.approx(1.0)


@pytest.mark.parametrize("curve, derivative, grid", [
    (mt.active_force_length, mt.active_force_length_derivative, np.linspace(0.2, 2.0, 91)),
    (mt.passive_force_length, mt.passive_force_length_derivative, np.linspace(0.2, 2.0, 91)),
    (mt.force_velocity, mt.force_velocity_derivative, np.linspace(-2.0, 2.0, 81)),
    (mt.tendon_force_length, mt.tendon_force_length_derivative, np.linspace(0.95, 1.06, 111)),
])
def test_curve_derivatives_match_finite_differences(curve, derivative, grid):
    expected = central_difference(curve, grid)
    assert derivative(grid) == pytest.approx(expected, rel=1e-6, abs=1e-6)


def test_force_velocity_is_strictly_increasing_with_exact_inverse():
    velocity = np.linspace(-3.0, 3.0, 601)
    assert np.all(mt.force_velocity_derivative(velocity) > 0.0)
    assert np.all(np.diff(mt.force_velocity(velocity)) > 0.0)
    assert mt.force_velocity_inverse(mt.force_velocity(velocity)) == pytest.approx(velocity,
                                                                                   abs=1e-12)


def test_passive_force_is_small_unless_stretched_and_grows_when_stretched():
    short = np.linspace(0.2, 1.0, 81)
    stretched = np.linspace(1.0, 1.8, 81)
    assert np.all(mt.passive_force_length(short) <= 0.0183)
    assert np.all(np.diff(mt.passive_force_length(stretched)) > 0.0)
    assert mt.passive_force_length(1.4) > 0.2
    assert mt.passive_force_length(1.8) > 3.0


# --- activation dynamics (Eq 5.1) ------------------------------------------------------------

def test_activation_follows_eq_5_1_and_rises_faster_than_it_decays():
    muscle = HillMuscle(**BENCH)  # tau_act = 15 ms, tau_deact = 50 ms (Thelen 2003)
    time = np.arange(0.0, 0.3005, 1e-3)
    length = np.full_like(time, 0.12)  # isometric
    rise = muscle.simulate(time, lambda t: 1.0, length, initial_activation=0.0).activation
    fall = muscle.simulate(time, lambda t: 0.0, length, initial_activation=1.0).activation
    # Analytic solutions of Eq 5.1, as time of reaching a: u = 1 from a = 0,
    # t = tau_act (-2 ln(1 - a) - 1.5 a); u = 0 from a = 1, t = -2 tau_deact ln(2a / (0.5 + 1.5a)).
    rising = (rise > 0.01) & (rise < 0.999)
    a = rise[rising]
    assert 0.015 * (-2.0 * np.log(1.0 - a) - 1.5 * a) == pytest.approx(time[rising], abs=2e-5)
    falling = (fall < 0.99) & (fall > 0.01)
    a = fall[falling]
    assert -0.1 * np.log(2.0 * a / (0.5 + 1.5 * a)) == pytest.approx(time[falling], abs=2e-5)
    rise_time = time[np.argmax(rise >= 0.9)]
    fall_time = time[np.argmax(fall <= 0.1)]
    assert rise_time < 0.5 * fall_time


# --- initialisation (Algorithm 5.2.1) --------------------------------------------------------

def test_equilibrium_solves_g_equals_zero():
    rng = np.random.default_rng(3)
    n = 50
    optimal = rng.uniform(0.02, 0.2, n)
    slack = rng.uniform(0.01, 0.3, n)
    pennation = rng.uniform(0.0, 0.5, n)
    muscle = HillMuscle(rng.uniform(100.0, 1000.0, n), optimal, 10.0 * optimal, slack, pennation)
    activation = rng.uniform(0.05, 1.0, n)
    mt_length = slack * rng.uniform(1.0, 1.05, n) + optimal * np.cos(pennation) * rng.uniform(
        0.6, 1.4, n)
    length = muscle.equilibrium_fiber_length(activation, mt_length)
    # g of Eq 5.6-5.7, written out with the public curves.
    cos_a = np.sqrt(1.0 - (np.sin(pennation) / length) ** 2)
    tendon = mt.tendon_force_length((mt_length - optimal * length * cos_a) / slack)
    g = mt.force_velocity_inverse((tendon / cos_a - mt.passive_force_length(length))
                                  / (activation * mt.active_force_length(length)))
    assert np.all(length > muscle.min_fiber_length)
    assert np.max(np.abs(g)) < 1e-9


def test_equilibrium_needs_no_activation():
    # a = 0 makes Eq 5.6 singular; the bracketed root of Eq 5.4 still exists: f_P cos = f_T.
    muscle = HillMuscle(**BENCH)
    length = muscle.equilibrium_fiber_length(0.0, 0.10 + 0.02 * 1.3)
    cos_a = np.sqrt(1.0 - (0.5 / length) ** 2)
    tendon = mt.tendon_force_length((0.126 - 0.02 * length * cos_a) / 0.10)
    assert mt.passive_force_length(length) * cos_a == pytest.approx(tendon, rel=1e-9)
    assert length > 1.0  # only a stretched fibre holds the tendon without activation
    time = np.arange(0.0, 0.2005, 1e-3)
    run = muscle.simulate(time, np.zeros_like(time), np.full_like(time, 0.126))
    assert run.fiber_length == pytest.approx(np.full_like(time, length), rel=1e-9)
    assert np.isnan(run.fiber_velocity[0])  # Eq 5.4 leaves it undetermined at a = 0
    assert np.max(np.abs(run.fiber_velocity[1:])) < 1e-9


def test_second_order_start_moves_with_the_slow_manifold():
    # Its fibre velocity at t0 is eps dh/dt, h the isometric equilibrium (Eq 5.8) along l_MT(t);
    # the first-order start is isometric.
    muscle = HillMuscle(**BENCH)
    time = np.arange(0.0, 0.0105, 1e-3)
    second = muscle.simulate(time, lambda t: 1.0, bench_mt_length)
    first = muscle.simulate(time, lambda t: 1.0, bench_mt_length, initialization="first_order")
    h_rate = central_difference(
        lambda t: muscle.equilibrium_fiber_length(1.0, bench_mt_length(t)), 0.0)
    assert second.fiber_velocity[0] == pytest.approx(0.02 / 0.11 * h_rate, rel=1e-4)
    assert first.fiber_velocity[0] == pytest.approx(0.0, abs=1e-9)
    assert first.fiber_length[0] == pytest.approx(
        muscle.equilibrium_fiber_length(1.0, bench_mt_length(0.0)), abs=1e-12)


def central_solution(muscle, time, excitation, mt_length, lead=2.0):
    """Tendon force of the run started `lead` seconds earlier: its transient is gone by time[0]."""
    earlier = np.arange(time[0] - lead, time[-1] + 1e-9, time[1] - time[0])
    return muscle.simulate(earlier, excitation, mt_length).tendon_force[-time.size:]


def test_benchmark_fig_5_3_initialised_start_beats_every_naive_start():
    starts = [0.6, 0.8, 1.0, 1.2, 1.4]
    time = np.arange(0.0, 1.0005, 1e-3)
    muscles = HillMuscle(**{k: np.full(len(starts), v) for k, v in BENCH.items()})
    one = HillMuscle(**BENCH)
    periodic = one.simulate(np.arange(0.0, 3.0005, 1e-3), lambda t: 1.0, bench_mt_length)
    central = periodic.tendon_force[2000:]
    # The periodic steady state is reached: the last two periods agree.
    assert np.max(np.abs(periodic.tendon_force[1000:2001] - central)) < 1e-9
    window = time <= 0.2 + 1e-9
    naive = muscles.simulate(time, lambda t: 1.0, bench_mt_length, initial_fiber_length=starts)
    naive_mspe = np.mean((naive.tendon_force[window] - central[window, None]) ** 2, axis=0)
    initialised = one.simulate(time, lambda t: 1.0, bench_mt_length)  # second order (default)
    mspe = np.mean((initialised.tendon_force[window] - central[window]) ** 2)
    first = one.simulate(time, lambda t: 1.0, bench_mt_length, initialization="first_order")
    first_mspe = np.mean((first.tendon_force[window] - central[window]) ** 2)
    # Measured: 7.8e-7 F_O² vs naive 8.3e-4 (l̃ = 0.8) to 2.6 (l̃ = 0.6); first order 4.0e-3.
    assert mspe < 1e-6
    assert np.min(naive_mspe) / mspe > 500.0
    assert first_mspe / mspe > 1000.0
    # Algorithm 5.2.1's O(ε) start still beats the naive starts except the one nearest to it.
    assert np.sum(naive_mspe > 10.0 * first_mspe) == 4


def test_rat_soleus_starts_without_transient():
    # u = 1, l_MT oscillating ±1 mm at 1 Hz about l_TS + l_MO cos(alpha_O), moving fastest at t0.
    muscle = HillMuscle(**RAT)

    def length(t):
        return 0.0171 * (1.0 + np.cos(np.radians(6.59))) + 1e-3 * np.sin(2.0 * np.pi * t)
    time = np.arange(0.0, 1.0005, 1e-3)
    central = central_solution(muscle, time, lambda t: 1.0, length)
    deviation = np.abs(muscle.simulate(time, lambda t: 1.0, length).tendon_force - central)
    first = muscle.simulate(time, lambda t: 1.0, length, initialization="first_order")
    # "No transient": the initialised run stays within 0.1 % F_O of the central solution from t0
    # (measured 0.054 %), while the O(ε) start is off by 20 % F_O at t0 (the fibre velocity
    # it neglects), decaying within 0.1 s.
    assert np.max(deviation) < 1e-3 * 1.79
    assert np.abs(first.tendon_force[0] - central[0]) > 0.15 * 1.79
    assert np.max(np.abs(first.tendon_force - central)[time > 0.1]) < 1e-3 * 1.79


# --- contraction dynamics (Eq 5.4, 5.5) ------------------------------------------------------

def eq_5_4_residual(muscle, run, activation, mt_length, fatigue=1.0):
    """[a f_L f_V + f_P] cos(alpha) - f_T on a simulation's outputs, in units of F_O."""
    fiber = fatigue * (activation * mt.active_force_length(run.fiber_length)
                       * mt.force_velocity(run.fiber_velocity)
                       + mt.passive_force_length(run.fiber_length))
    return fiber * np.cos(run.pennation) - run.tendon_force / muscle.max_isometric_force


def test_simulation_satisfies_eq_5_4_and_geometry_for_many_muscles():
    rng = np.random.default_rng(7)
    n = 6
    optimal = rng.uniform(0.05, 0.15, n)
    slack = rng.uniform(0.02, 0.2, n)
    pennation = rng.uniform(0.0, 0.4, n)
    muscles = HillMuscle(rng.uniform(200.0, 800.0, n), optimal, 10.0 * optimal, slack, pennation)
    time = np.arange(0.0, 0.5005, 2e-3)
    excitation = 0.5 + 0.45 * np.sin(2.0 * np.pi * np.outer(time, rng.uniform(1.0, 3.0, n)))
    mt_length = slack + optimal * np.cos(pennation) * (
        1.0 + 0.2 * np.sin(2.0 * np.pi * np.outer(time, rng.uniform(0.5, 2.0, n))))
    run = muscles.simulate(time, excitation, mt_length)
    assert run.tendon_force.shape == (time.size, n)
    assert np.max(np.abs(eq_5_4_residual(muscles, run, run.activation, mt_length))) < 1e-9
    # Constant fibre height (Eq 5.3) and l_M cos(alpha) + l_T = l_MT.
    assert run.fiber_length * np.sin(run.pennation) == pytest.approx(
        np.broadcast_to(np.sin(pennation), (time.size, n)), abs=1e-12)
    # Each muscle alone gives the same answer as the vectorised call.
    k = 4
    alone = HillMuscle(muscles.max_isometric_force[k], optimal[k], 10.0 * optimal[k], slack[k],
                       pennation[k]).simulate(time, excitation[:, k], mt_length[:, k])
    assert alone.tendon_force == pytest.approx(run.tendon_force[:, k], rel=1e-10, abs=1e-9)


def test_integration_converges_with_step_size():
    muscle = HillMuscle(**BENCH)
    time = np.arange(0.0, 0.5005, 5e-3)
    runs = [muscle.simulate(time, lambda t: 1.0, bench_mt_length, max_step=step).tendon_force
            for step in (2e-3, 1e-3, 2.5e-4)]
    error_coarse, error_fine = (np.max(np.abs(run - runs[-1])) for run in runs[:2])
    # Measured: 1.8e-5 and 4.8e-6 F_O (F_O = 1 N), through the slack-tendon phase.
    assert error_coarse < 1e-4
    assert error_fine < error_coarse / 3.0


def test_short_fibre_clamp_holds_the_fibre_at_its_minimum_length():
    # alpha_O = 0: clamp at 0.2, the stand-in for f_L^-1(0). l_MT shortens by 8.5 cm to 11.5 cm:
    # the fibre follows down to its clamp length, then the tendon goes slack (Eq 5.5).
    muscle = HillMuscle(100.0, 0.1, 1.0, 0.1, 0.0)
    time = np.arange(0.0, 0.5005, 1e-3)
    mt_length = np.maximum(0.2 - 0.4 * time, 0.115)
    run = muscle.simulate(time, np.ones_like(time), mt_length, initial_fiber_length=1.0)
    assert np.min(run.fiber_length) >= mt.MIN_NORMALIZED_FIBER_LENGTH - 1e-12
    held = run.fiber_length <= mt.MIN_NORMALIZED_FIBER_LENGTH + 1e-12
    assert held[-1] and np.sum(held) > 100
    assert np.all(run.fiber_velocity[held] == 0.0)
    assert np.max(run.tendon_force[held]) < 1e-3 * 100.0


def test_fatigue_scales_the_fibre_force():
    # Isometric, u = 1: with F_O(t) = F_O (1 - lambda_f t) Eq 5.4 holds with the fibre side scaled.
    lam = 0.5
    muscle = HillMuscle(**BENCH, fatigue_rate=lam)
    fresh = HillMuscle(**BENCH)
    time = np.arange(0.0, 1.0005, 1e-2)
    mt_length = np.full_like(time, 0.12)
    run = muscle.simulate(time, np.ones_like(time), mt_length, initialization="first_order")
    reference = fresh.simulate(time, np.ones_like(time), mt_length, initialization="first_order")
    assert np.max(np.abs(eq_5_4_residual(muscle, run, 1.0, mt_length, 1.0 - lam * time))) < 1e-9
    assert run.tendon_force[0] == pytest.approx(reference.tendon_force[0])
    assert run.tendon_force[-1] < 0.8 * reference.tendon_force[-1]


# --- bad input -------------------------------------------------------------------------------

@pytest.mark.parametrize("change, message", [
    (dict(max_isometric_force=-1.0), r"max_isometric_force = -1.0 N; it must be > 0"),
    (dict(optimal_fiber_length=[0.1, 0.0]), r"optimal_fiber_length\[1\] = 0.0 m"),
    (dict(pennation_at_optimal=np.pi / 2), r"pennation_at_optimal = 1.57\d* rad; it must be in"),
    (dict(deactivation_time=0.0), r"deactivation_time = 0.0 s"),
    (dict(max_contraction_velocity=np.nan), r"max_contraction_velocity = nan"),
    (dict(max_isometric_force=[1.0, 2.0], tendon_slack_length=[0.1, 0.1, 0.1]),
     r"equal lengths.*'max_isometric_force': 2.*'tendon_slack_length': 3"),
    (dict(fatigue_rate=-0.1), r"fatigue_rate = -0.1 1/s"),
])
def test_bad_parameters_are_named(change, message):
    with pytest.raises(InvalidParameterError, match=message):
        HillMuscle(**{**BENCH, **change})


@pytest.mark.parametrize("arguments, message", [
    (dict(excitation=np.r_[np.ones(5), 1.2, np.ones(4)]),
     r"excitation at time\[5\] = 0.05 s is 1.2; it must be in \[0, 1\]"),
    (dict(excitation=lambda t: -0.5), r"excitation at time\[0\] = 0 s is -0.5"),
    (dict(mt_length=np.r_[np.full(7, 0.12), -0.01, 0.12, 0.12]),
     r"mt_length at time\[7\] = 0.07 s is -0.01; it must be longer than the shortest possible"),
    (dict(time=np.r_[0.0, 0.1, 0.1, 0.3], excitation=np.ones(4), mt_length=np.full(4, 0.12)),
     r"time\[2\] = 0.1 s ≤ time\[1\] = 0.1 s"),
    (dict(excitation=np.ones(9)), r"excitation has shape \(9,\) but time has 10 samples"),
    (dict(mt_length=lambda t: [0.12, 0.12]), r"mt_length\(t\) returned shape \(2,\)"),
    (dict(initial_fiber_length=0.4), r"initial_fiber_length = 0.4; it must be ≥ min_fiber_length"),
    (dict(initial_activation=2.0), r"initial_activation = 2.0; it must be in \[0, 1\]"),
    (dict(initialization="third_order"), r"initialization = 'third_order'"),
])
def test_bad_simulation_input_says_what_and_where(arguments, message):
    muscle = HillMuscle(**BENCH)
    call = dict(time=np.arange(10) * 0.01, excitation=np.ones(10), mt_length=np.full(10, 0.12))
    call.update(arguments)
    with pytest.raises(InvalidParameterError, match=message):
        muscle.simulate(**call)


def test_bad_input_for_many_muscles_names_the_muscle():
    muscles = HillMuscle(**{k: np.full(3, v) for k, v in BENCH.items()}, fatigue_rate=[0, 0, 2.0])
    time = np.arange(10) * 0.01
    excitation = np.ones((10, 3))
    excitation[4, 2] = 1.5
    with pytest.raises(InvalidParameterError, match=r"time\[4\] = 0.04 s \(muscle 2\) is 1.5"):
        muscles.simulate(time, excitation, np.full(10, 0.12))
    with pytest.raises(InvalidParameterError, match=r"excitation has shape \(10, 2\)"):
        muscles.simulate(time, np.ones((10, 2)), np.full(10, 0.12))
    with pytest.raises(InvalidParameterError, match=r"fatigue_rate 2 1/s x duration 1.9 s"):
        muscles.simulate(np.arange(20) * 0.1, np.ones(20), np.full(20, 0.12))
    with pytest.raises(InvalidParameterError, match=r"initial_fiber_length has shape \(2,\)"):
        muscles.simulate(time, np.ones(10), np.full(10, 0.12), initial_fiber_length=[1.0, 1.0])
    with pytest.raises(InvalidParameterError, match=r"activation 1.5 is outside \[0, 1\]"):
        muscles.equilibrium_fiber_length([0.5, 1.5, 1.0], 0.12)
