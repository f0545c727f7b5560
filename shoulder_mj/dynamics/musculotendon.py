"""Hill-type musculotendon model with a singularity-free initialisation (SPEC §5, thesis ch. 5).

Normalisation (SPEC §5): forces by the maximal isometric force F_O, fibre length by the optimal
fibre length l_MO, fibre velocity by the maximal contraction velocity v_MO, tendon length by the
tendon slack length l_TS. A `HillMuscle` holds one muscle (scalar parameters) or N muscles
(equal-length parameter arrays); every method is vectorised over them.

Curves (all C-infinity):
- active force-length, passive force-length, force-velocity: De Groote et al. 2016, "Evaluation
  of direct collocation optimal control problem formulations for solving the muscle redundancy
  problem", Ann Biomed Eng 44:2922-2936 (coefficients in reference/muscle_curves.md).
- tendon force-strain: the De Groote et al. 2016 exponential, with the strain at F_O set to 4 %
  (Thelen 2003; SPEC §5 asks for f_T ~ 1 near 3-4 % strain) and its -0.2 floor below slack
  length removed by a smooth maximum with 0 (softplus), so that f_T ~ 0 at and below slack.

Contraction dynamics are integrated in the implicit form (Eq 5.4) by an L-stable SDIRK method;
the start is Algorithm 5.2.1 (first order) or, by default, its O(ε²) refinement. Choices and
measured benchmarks: docs/musculotendon.md.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import expit

from shoulder_mj.errors import InvalidParameterError, SolverError

Array = NDArray[np.float64]
Signal = ArrayLike | Callable[[float], ArrayLike]

# De Groote et al. 2016 active force-length: three Gaussians b1 exp(-(l - b2)² / (2 (b3 + b4 l)²)).
_FL_B1, _FL_B2, _FL_B3, _FL_B4 = np.array([(0.81507, 1.05503, 0.16238, 0.06330),
                                           (0.43300, 0.71678, -0.02995, 0.20036),
                                           (0.1, 1.0, 0.35355, 0.0)]).T
# De Groote et al. 2016 passive force-length: (exp(k (l - 1) / e0) - c) / (exp(k) - c).
_PASSIVE_K, _PASSIVE_STRAIN = 4.0, 0.6
_PASSIVE_C = np.exp(_PASSIVE_K * (0.2 - 1.0) / _PASSIVE_STRAIN)
_PASSIVE_SCALE = np.exp(_PASSIVE_K) - _PASSIVE_C
# De Groote et al. 2016 force-velocity: d1 asinh(d2 v + d3) + d4.
_FV_D1, _FV_D2, _FV_D3, _FV_D4 = -0.32113, -8.149, -0.374, 0.88253
# Tendon: 0.2 (exp(k (l_T - 1)) - 1) reaches 1 at TENDON_STRAIN_AT_MAX_FORCE; softplus sharpness.
TENDON_STRAIN_AT_MAX_FORCE = 0.04
_TENDON_K = np.log(6.0) / TENDON_STRAIN_AT_MAX_FORCE
_TENDON_SOFTPLUS = 100.0
# De Groote et al. 2016 minimum normalised fibre length (their passive curve is zero there and
# f_L(0.2) = 0.008). Their f_L has no root, so this stands in for f_L^-1(0) in the clamp, Eq 5.5.
MIN_NORMALIZED_FIBER_LENGTH = 0.2

# Implicit integrator: 3-stage SDIRK, order 3, L-stable and stiffly accurate (Alexander 1977,
# SIAM J Numer Anal 14:1006-1021). Row i holds the stage's weights a_ij (j < i).
_GAMMA = 0.435866521508459
_STAGE_TIMES = (_GAMMA, (1.0 + _GAMMA) / 2.0, 1.0)
_STAGE_WEIGHTS = ((), ((1.0 - _GAMMA) / 2.0,),
                  (-1.5 * _GAMMA**2 + 4.0 * _GAMMA - 0.25, 1.5 * _GAMMA**2 - 5.0 * _GAMMA + 1.25))
# Fibre-length root bracket: f_P(4) cos(alpha) > 1e6 exceeds any tendon force at or below slack.
_BRACKET_LENGTH = 4.0
_NEWTON_TOLERANCE = 1e-10  # on the step in l̃_M; Newton's error after it is ~1e-20
_NEWTON_MAX_ITERATIONS = 100


def _active_fl(length: Array) -> tuple[Array, Array]:
    length = length[..., np.newaxis]  # last axis: the three Gaussians
    width = _FL_B3 + _FL_B4 * length
    z = (length - _FL_B2) / width
    term = _FL_B1 * np.exp(-0.5 * z * z)
    return term.sum(-1), -(term * z * (_FL_B3 + _FL_B4 * _FL_B2) / width**2).sum(-1)


def _passive_fl(length: Array) -> tuple[Array, Array]:
    growth = np.exp(_PASSIVE_K * (length - 1.0) / _PASSIVE_STRAIN)
    slope = _PASSIVE_K / _PASSIVE_STRAIN * growth / _PASSIVE_SCALE
    return (growth - _PASSIVE_C) / _PASSIVE_SCALE, slope


def _fv(velocity: Array) -> tuple[Array, Array]:
    x = _FV_D2 * velocity + _FV_D3
    return _FV_D1 * np.arcsinh(x) + _FV_D4, _FV_D1 * _FV_D2 / np.sqrt(x * x + 1.0)


def _tendon_fl(length: Array) -> tuple[Array, Array]:
    growth = np.exp(np.minimum(_TENDON_K * (length - 1.0), 700.0))  # finite beyond 16x slack
    exponential = 0.2 * (growth - 1.0)
    value = np.logaddexp(0.0, _TENDON_SOFTPLUS * exponential) / _TENDON_SOFTPLUS
    return value, expit(_TENDON_SOFTPLUS * exponential) * 0.2 * _TENDON_K * growth


def active_force_length(fiber_length: ArrayLike) -> Array:
    """f_L(l̃_M), SPEC §5 Eq 5.2: De Groote et al. 2016 sum of three Gaussians; f_L(1) ≈ 1.

    fiber_length: normalised fibre length l_M / l_MO, valid for l̃_M ≥ 0.2.
    """
    return _active_fl(np.asarray(fiber_length, float))[0]


def active_force_length_derivative(fiber_length: ArrayLike) -> Array:
    """d f_L / d l̃_M (SPEC §5 Eq 5.2), used by the Newton iteration on Eq 5.4."""
    return _active_fl(np.asarray(fiber_length, float))[1]


def passive_force_length(fiber_length: ArrayLike) -> Array:
    """f_P(l̃_M), SPEC §5 Eq 5.2: De Groote et al. 2016, (exp(4 (l̃ - 1) / 0.6) - c) / (e⁴ - c),
    c = exp(4 (0.2 - 1) / 0.6): 0 at l̃ = 0.2, 0.018 at l̃ = 1, 1 at l̃ = 1.6.

    The seed fit 0.067 exp(3.832 (l̃ - 1)) + 0.00378 (SPEC §5) gives 0.07 F_O at and below optimal
    length; De Groote's curve is chosen because it stays near zero when the fibre is not stretched.
    """
    return _passive_fl(np.asarray(fiber_length, float))[0]


def passive_force_length_derivative(fiber_length: ArrayLike) -> Array:
    """d f_P / d l̃_M (SPEC §5 Eq 5.2)."""
    return _passive_fl(np.asarray(fiber_length, float))[1]


def force_velocity(fiber_velocity: ArrayLike) -> Array:
    """f_V(ṽ_M), SPEC §5 Eq 5.4: De Groote et al. 2016, d1 asinh(d2 ṽ + d3) + d4.

    fiber_velocity: normalised fibre velocity v_M / v_MO, positive when lengthening. Strictly
    increasing on the whole real line: f_V(-1) = 0, f_V(0) = 1, f_V(1) = 1.79.
    """
    return _fv(np.asarray(fiber_velocity, float))[0]


def force_velocity_derivative(fiber_velocity: ArrayLike) -> Array:
    """d f_V / d ṽ_M (SPEC §5 Eq 5.4), positive everywhere."""
    return _fv(np.asarray(fiber_velocity, float))[1]


def force_velocity_inverse(force: ArrayLike) -> Array:
    """f_V⁻¹, SPEC §5 Eq 5.6, in closed form: (sinh((f - d4) / d1) - d3) / d2."""
    return (np.sinh((np.asarray(force, float) - _FV_D4) / _FV_D1) - _FV_D3) / _FV_D2


def tendon_force_length(tendon_length: ArrayLike) -> Array:
    """f_T(l̃_T), SPEC §5 Eq 5.2: softplus_β(0.2 (exp(k (l̃_T - 1)) - 1)), β = 100,
    k = ln 6 / 0.04 (De Groote et al. 2016 with Thelen 2003's 4 % strain at F_O).

    tendon_length: normalised tendon length l_T / l_TS. f_T(1) = ln 2 / β = 0.007 at slack,
    7e-6 at 0.99, < 1e-7 below 0.98; f_T(1.02) = 0.29, f_T(1.04) = 1. The SPEC seed fit
    0.3791 exp(26.357 (l̃_T - 1)) + 0.0062 has the same exponential shape but carries 0.385 F_O
    at slack length (SPEC §5).
    """
    return _tendon_fl(np.asarray(tendon_length, float))[0]


def tendon_force_length_derivative(tendon_length: ArrayLike) -> Array:
    """d f_T / d l̃_T (SPEC §5 Eq 5.2), positive everywhere."""
    return _tendon_fl(np.asarray(tendon_length, float))[1]


@dataclass(frozen=True)
class MuscleSimulation:
    """Result of `HillMuscle.simulate`: arrays of shape (n_samples,) for one muscle, else
    (n_samples, n_muscles), sampled on `time`."""

    time: Array  # [s]
    activation: Array  # a in [0, 1]
    fiber_length: Array  # l_M / l_MO
    fiber_velocity: Array  # v_M / v_MO, positive when lengthening; NaN at t0 if a(t0) = 0
    pennation: Array  # alpha [rad]
    tendon_force: Array  # F_T [N]


def _parameter(name: str, value: ArrayLike, unit: str, valid: Callable[[Array], Array],
               requirement: str) -> Array:
    """A scalar or 1-D array parameter, checked once at the API boundary (STYLE §4-5)."""
    array = np.array(value, float)
    if array.ndim > 1:
        raise InvalidParameterError(f"{name} must be a scalar or a 1-D array, "
                                    f"got shape {array.shape}")
    with np.errstate(invalid="ignore"):
        bad = ~(np.isfinite(array) & valid(array))
    if bad.any():
        where = "" if array.ndim == 0 else f"[{np.flatnonzero(bad)[0]}]"
        unit = f" {unit}" if unit else ""
        raise InvalidParameterError(
            f"{name}{where} = {float(array[bad].flat[0])!r}{unit}; it must be {requirement}")
    return array


def _check_samples(name: str, samples: Array, time: Array, bad: Array, requirement: str,
                   bound: Array | None = None) -> None:
    """Raise naming the first bad sample of an input (rows: time samples, columns: muscles)."""
    if bad.any():
        index = tuple(np.argwhere(bad)[0])
        muscle = f" (muscle {index[1]})" if len(index) == 2 else ""
        limit = "" if bound is None else f" {np.broadcast_to(bound, samples.shape)[index]:g} m"
        raise InvalidParameterError(f"{name} at time[{index[0]}] = {time[index[0]]:g} s{muscle} "
                                    f"is {samples[index]:g}; it must be {requirement}{limit}")


def _positive(x: Array) -> Array:
    return x > 0.0


class HillMuscle:
    """Hill-type musculotendon (SPEC §5, thesis Fig 5.2): activation dynamics (Eq 5.1), a
    contractile and a parallel elastic fibre element at pennation alpha with constant fibre
    height (Eq 5.3), and an elastic tendon in series (Eq 5.2, 5.4).

    Parameters (SI units, scalars or equal-length 1-D arrays for N muscles):
        max_isometric_force F_O [N] > 0, optimal_fiber_length l_MO [m] > 0,
        max_contraction_velocity v_MO [m/s] > 0, tendon_slack_length l_TS [m] > 0,
        pennation_at_optimal alpha_O [rad] in [0, pi/2), activation_time tau_act [s] > 0 and
        deactivation_time tau_deact [s] > 0 (defaults: Thelen 2003), fatigue_rate lambda_f
        [1/s] ≥ 0 (thesis 5.4): the fibre's F_O(t) = F_O (1 - lambda_f (t - t0)) on the fibre
        side of Eq 5.2, the tendon keeps F_O; default 0 (off).
    """

    def __init__(self, max_isometric_force: ArrayLike, optimal_fiber_length: ArrayLike,
                 max_contraction_velocity: ArrayLike, tendon_slack_length: ArrayLike,
                 pennation_at_optimal: ArrayLike, activation_time: ArrayLike = 0.015,
                 deactivation_time: ArrayLike = 0.050, fatigue_rate: ArrayLike = 0.0) -> None:
        self.max_isometric_force: Array = _parameter(
            "max_isometric_force", max_isometric_force, "N", _positive, "> 0")
        self.optimal_fiber_length: Array = _parameter(
            "optimal_fiber_length", optimal_fiber_length, "m", _positive, "> 0")
        self.max_contraction_velocity: Array = _parameter(
            "max_contraction_velocity", max_contraction_velocity, "m/s", _positive, "> 0")
        self.tendon_slack_length: Array = _parameter(
            "tendon_slack_length", tendon_slack_length, "m", _positive, "> 0")
        self.pennation_at_optimal: Array = _parameter(
            "pennation_at_optimal", pennation_at_optimal, "rad",
            lambda x: (x >= 0.0) & (x < np.pi / 2), "in [0, pi/2)")
        self.activation_time: Array = _parameter(
            "activation_time", activation_time, "s", _positive, "> 0")
        self.deactivation_time: Array = _parameter(
            "deactivation_time", deactivation_time, "s", _positive, "> 0")
        self.fatigue_rate: Array = _parameter(
            "fatigue_rate", fatigue_rate, "1/s", lambda x: x >= 0.0, "≥ 0")
        parameters = dict(vars(self))
        sizes = {name: array.size for name, array in parameters.items() if array.ndim == 1}
        if len(set(sizes.values())) > 1:
            raise InvalidParameterError(f"parameter arrays must have equal lengths, got {sizes}")
        self.shape: tuple[int, ...] = (sizes.popitem()[1],) if sizes else ()
        """() for one muscle, (N,) for N muscles."""
        for name, array in parameters.items():
            setattr(self, name, np.broadcast_to(array, self.shape).copy())
        self._sin_pennation = np.sin(self.pennation_at_optimal)
        self._time_scale = self.optimal_fiber_length / self.max_contraction_velocity  # ε, Eq 5.7
        self.min_fiber_length: Array = np.maximum(MIN_NORMALIZED_FIBER_LENGTH, self._sin_pennation)
        """Normalised clamp length max(f_L⁻¹(0), sin alpha_O) of Eq 5.5."""
        self.min_mt_length: Array = self.optimal_fiber_length * np.sqrt(
            self.min_fiber_length**2 - self._sin_pennation**2)
        """Shortest possible musculotendon length [m]: fibre at its clamp length, tendon of zero
        length (a tendon shorter than slack is slack: f_T ~ 0)."""

    # --- contraction dynamics --------------------------------------------------------------

    def _tendon_length(self, fiber_length: Array, mt_length: ArrayLike) -> Array:
        """l̃_T = (l_MT - l_MO sqrt(l̃_M² - sin² alpha_O)) / l_TS, Eq 5.3-5.4."""
        depth = np.sqrt(fiber_length**2 - self._sin_pennation**2)
        return (mt_length - self.optimal_fiber_length * depth) / self.tendon_slack_length

    def _residual(self, length: Array, velocity: ArrayLike, velocity_slope: ArrayLike,
                  activation: ArrayLike, mt_length: ArrayLike,
                  fatigue: ArrayLike) -> tuple[Array, Array]:
        """Implicit contraction dynamics, Eq 5.4, as a residual r (fibre side minus tendon side,
        in F_O) and its derivative in l̃_M, where ṽ_M may depend on l̃_M with slope
        velocity_slope. Unlike the explicit Eq 5.6 it divides by neither a nor f_L."""
        sin_a = self._sin_pennation
        depth = np.sqrt(length**2 - sin_a**2)  # l_M cos(alpha) / l_MO, Eq 5.3
        cos_a = depth / length
        fl, fl_slope = _active_fl(length)
        fv, fv_slope = _fv(np.asarray(velocity, float))
        fp, fp_slope = _passive_fl(length)
        ratio = self.optimal_fiber_length / self.tendon_slack_length
        ft, ft_slope = _tendon_fl(mt_length / self.tendon_slack_length - ratio * depth)
        fiber = fatigue * (activation * fl * fv + fp)
        fiber_slope = fatigue * (activation * (fl_slope * fv + fl * fv_slope * velocity_slope)
                                 + fp_slope)
        residual = fiber * cos_a - ft
        slope = (fiber_slope * cos_a + fiber * sin_a**2 / (length**2 * depth)
                 + ft_slope * ratio * length / depth)
        return residual, slope

    def _solve_fiber_length(self, residual: Callable[[Array], tuple[Array, Array]], guess: Array,
                            mt_length: ArrayLike, upper_at_least: ArrayLike = 0.0) -> Array:
        """Root in l̃_M of a residual of Eq 5.4, by Newton's method kept inside a bracket
        [min_fiber_length, hi] by bisection; where the residual is ≥ 0 already at
        min_fiber_length the fibre stays at its clamp length (Eq 5.5). hi is ≥ 4, ≥ the length
        at which the tendon is slack and ≥ upper_at_least (the stage's base length, so that
        ṽ_M ≥ 0 there): the passive force f_P(4) cos(alpha) > 1e6 then exceeds f_T, so the
        residual is positive at hi and a negative residual at lo brackets a root: no
        singularity can stop the search (Algorithm 5.2.1)."""
        slack_depth = (np.maximum(mt_length - self.tendon_slack_length, 0.0)
                       / self.optimal_fiber_length)
        lo = np.broadcast_to(self.min_fiber_length, guess.shape)
        hi = np.maximum(np.maximum(_BRACKET_LENGTH, upper_at_least),
                        np.sqrt(slack_depth**2 + self._sin_pennation**2))
        # At l̃_M = sin(alpha_O), cos(alpha) = 0 and the slope is infinite (NaN if the fibre side is
        # negative there): bisection takes over from Newton there.
        with np.errstate(divide="ignore", invalid="ignore"):
            clamped = residual(lo)[0] >= 0.0
            length = np.where(clamped, lo, np.clip(guess, lo, hi))
            previous = hi - lo
            for _ in range(_NEWTON_MAX_ITERATIONS):
                value, slope = residual(length)
                negative = value < 0.0
                lo = np.where(negative, length, lo)
                hi = np.where(negative, hi, length)
                newton = length - value / slope
                # Newton while it stays in the bracket and at least halves the step of two
                # iterations ago (rtsafe, Press et al.); bisection otherwise, so a residual whose
                # Newton steps cycle still converges
                newton_ok = ((newton >= lo) & (newton <= hi) & np.isfinite(slope)
                             & (np.abs(newton - length) < 0.5 * np.abs(previous)))
                step = np.where(clamped, 0.0, np.where(newton_ok, newton, 0.5 * (lo + hi)) - length)
                previous = np.where(clamped, previous, step)
                length = length + step
                # done when every last step was small and a Newton step (a tiny bisection step
                # can sit where the residual is still steep), or the bracket has closed
                small = np.abs(step) <= _NEWTON_TOLERANCE
                if np.all(small & (newton_ok | clamped | (hi - lo <= 1e-15))):
                    return length
        raise SolverError(f"fibre length (Eq 5.4) not converged in {_NEWTON_MAX_ITERATIONS} "
                          f"iterations: last steps {step}, brackets [{lo}, {hi}]")

    def _equilibrium(self, activation: ArrayLike, mt_length: ArrayLike,
                     velocity: ArrayLike = 0.0) -> Array:
        """Fibre length at which Eq 5.4 holds with fibre velocity ṽ_M (0: g = 0, Eq 5.8)."""
        guess = np.ones(np.broadcast_shapes(np.shape(activation), np.shape(mt_length),
                                            np.shape(velocity), self.shape))
        return self._solve_fiber_length(
            lambda length: self._residual(length, velocity, 0.0, activation, mt_length, 1.0),
            guess, mt_length)

    def equilibrium_fiber_length(self, activation: ArrayLike, mt_length: ArrayLike) -> Array:
        """Isometric-equilibrium normalised fibre length h(a, l_MT), the root of g = 0 (Eq 5.8):
        Algorithm 5.2.1, step 2. Solved as Eq 5.4 at ṽ_M = 0 in multiplied-out form on a
        bracket, hence free of the singularities of Eq 5.6 (a = 0, f_L = 0, cos alpha = 0).

        activation: a in [0, 1]; mt_length: l_MT [m] > min_mt_length; broadcast with the muscles.
        """
        activation = np.asarray(activation, float)
        mt_length = np.asarray(mt_length, float)
        bad = ~((activation >= 0.0) & (activation <= 1.0))
        if bad.any():
            raise InvalidParameterError(f"activation {activation[bad].flat[0]:g} is outside [0, 1]")
        too_short = ~(mt_length > self.min_mt_length)
        if too_short.any():
            raise InvalidParameterError(
                f"mt_length {np.broadcast_to(mt_length, too_short.shape)[too_short][0]:g} m must "
                f"exceed the shortest possible musculotendon length "
                f"{np.broadcast_to(self.min_mt_length, too_short.shape)[too_short][0]:g} m")
        return self._equilibrium(activation, mt_length)

    def _slow_manifold_start(self, activation: Array, activation_rate: Array, mt_length: Array,
                             mt_velocity: Array) -> Array:
        """O(ε²) start: the fibre length at which Eq 5.4 holds with the velocity of the O(ε)
        slow manifold h(a(t), l_MT(t)) (Eq 5.8). dh/dt = -(∂r/∂t) / (∂r/∂l̃_M) by implicit
        differentiation of r(t, h) = 0 (r: Eq 5.4 at ṽ_M = 0). Expanding l̃_M = h + ε h₁ in
        Eq 5.7 gives ε h₁ = ε (dh/dt) / (∂g/∂l̃_M), which this root matches to O(ε²)."""
        first = self._equilibrium(activation, mt_length)
        slope = self._residual(first, 0.0, 0.0, activation, mt_length, 1.0)[1]
        cos_a = np.sqrt(1.0 - (self._sin_pennation / first) ** 2)
        fl, fp = _active_fl(first)[0], _passive_fl(first)[0]
        tendon_slope = _tendon_fl(self._tendon_length(first, mt_length))[1]
        rate = ((activation_rate * fl - self.fatigue_rate * (activation * fl + fp)) * cos_a
                - tendon_slope * mt_velocity / self.tendon_slack_length)  # ∂r/∂t
        return self._equilibrium(activation, mt_length, -self._time_scale * rate / slope)

    def _fiber_velocity(self, length: Array, activation: Array, mt_length: Array) -> Array:
        """Normalised fibre velocity from the explicit form, Eq 5.6, with the clamp Eq 5.5;
        NaN where a f_L cos(alpha) = 0, where Eq 5.4 leaves the velocity undetermined."""
        cos_a = np.sqrt(1.0 - (self._sin_pennation / length) ** 2)
        tendon = _tendon_fl(self._tendon_length(length, mt_length))[0]
        active = activation * _active_fl(length)[0]
        determined = active * cos_a > 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            velocity = force_velocity_inverse(
                (tendon / cos_a - _passive_fl(length)[0]) / np.where(determined, active, 1.0))
        clamped = (length <= self.min_fiber_length) & (velocity < 0.0)
        return np.where(determined, np.where(clamped, 0.0, velocity), np.nan)

    # --- activation dynamics ---------------------------------------------------------------

    def _activation_rate(self, activation: Array, excitation: Array) -> Array:
        """da/dt = (u - a) / tau(a, u), Eq 5.1 in the SPEC §5 form: tau_act (0.5 + 1.5 a) when
        u > a, tau_deact / (0.5 + 1.5 a) otherwise (the faster tau_act activates)."""
        tau = np.where(excitation > activation, self.activation_time * (0.5 + 1.5 * activation),
                       self.deactivation_time / (0.5 + 1.5 * activation))
        return (excitation - activation) / tau

    def _activation_stage(self, base: Array, excitation: Array, step: float) -> Array:
        """Implicit stage a = base + step da/dt(a, u) of Eq 5.1, in closed form: a quadratic
        whose positive root lies between base and u, so that u > a exactly when u > base."""
        tau_act, tau_deact = self.activation_time, self.deactivation_time
        rising = excitation > base
        quadratic = np.where(rising, 1.5 * tau_act, 1.5 * step)
        linear = np.where(rising, tau_act * (0.5 - 1.5 * base) + step,
                          tau_deact + step * (0.5 - 1.5 * excitation))
        constant = np.where(rising, 0.5 * tau_act * base + step * excitation,
                            tau_deact * base + 0.5 * step * excitation)
        return 2.0 * constant / (linear + np.sqrt(linear**2 + 4.0 * quadratic * constant))

    # --- simulation ------------------------------------------------------------------------

    def _per_muscle(self, name: str, value: ArrayLike, valid: Callable[[Array], Array],
                    requirement: str) -> Array:
        """A scalar or one value per muscle, validated (STYLE §4-5)."""
        try:
            array = np.broadcast_to(np.asarray(value, float), self.shape)
        except ValueError:
            raise InvalidParameterError(f"{name} has shape {np.shape(value)}; expected a scalar "
                                        f"or shape {self.shape}") from None
        return _parameter(name, array, "", valid, requirement)

    def _signal(self, name: str, value: Signal,
                time: Array) -> tuple[Callable[[float], Array], Array]:
        """An input as a function of t [s] (linear between samples for arrays) and its samples
        on time, of shape (n_samples,) + self.shape."""
        shape = (time.size,) + self.shape
        if callable(value):
            def at(t: float) -> Array:
                result = np.asarray(value(t), float)
                if result.shape not in ((), self.shape):
                    raise InvalidParameterError(f"{name}(t) returned shape {result.shape}; "
                                                f"expected a scalar or shape {self.shape}")
                return np.broadcast_to(result, self.shape)
            return at, np.array([at(t) for t in time])
        samples = np.asarray(value, float)
        if samples.shape not in (shape, shape[:1]):
            raise InvalidParameterError(
                f"{name} has shape {samples.shape} but time has {time.size} samples: expected "
                f"shape {' or '.join(sorted({str(shape[:1]), str(shape)}))}")
        if samples.ndim < len(shape):  # one column shared by all muscles
            samples = samples[:, np.newaxis]
        samples = np.broadcast_to(samples, shape)

        def interpolate(t: float) -> Array:
            k = min(int(np.searchsorted(time, t, side="right")) - 1, time.size - 2)
            weight = (t - time[k]) / (time[k + 1] - time[k])
            return samples[k] + weight * (samples[k + 1] - samples[k])
        return interpolate, samples

    def _step(self, t: float, h: float, activation: Array, length: Array, rate: Array,
              excitation_at: Callable[[float], Array], mt_length_at: Callable[[float], Array],
              start_time: float) -> tuple[Array, Array, Array]:
        """One SDIRK step from t to t + h of Eq 5.1 and Eq 5.4 (SPEC §5). Each stage solves
        Eq 5.4 for l̃_M at ṽ_M = ε (l̃_M - base) / (gamma h), the activation stage in closed
        form; the last stage is the new state (stiffly accurate). Returns a, l̃_M, d l̃_M/dt."""
        activation_rates: list[Array] = []
        length_rates: list[Array] = []
        speed = self._time_scale / (_GAMMA * h)  # d ṽ_M / d l̃_M in a stage
        for c, weights in zip(_STAGE_TIMES, _STAGE_WEIGHTS):
            stage_time = t + c * h
            base_activation = np.clip(
                activation + h * sum(w * r for w, r in zip(weights, activation_rates)), 0.0, 1.0)
            base_length = length + h * sum(w * r for w, r in zip(weights, length_rates))
            stage_activation = self._activation_stage(base_activation, excitation_at(stage_time),
                                                      _GAMMA * h)
            stage_mt_length = mt_length_at(stage_time)
            fatigue = 1.0 - self.fatigue_rate * (stage_time - start_time)
            stage_length = self._solve_fiber_length(
                lambda x: self._residual(x, speed * (x - base_length), speed, stage_activation,
                                         stage_mt_length, fatigue),
                base_length + _GAMMA * h * rate, stage_mt_length, base_length)
            activation_rates.append((stage_activation - base_activation) / (_GAMMA * h))
            rate = (stage_length - base_length) / (_GAMMA * h)
            length_rates.append(rate)
        return stage_activation, stage_length, rate

    def simulate(self, time: ArrayLike, excitation: Signal, mt_length: Signal,
                 initial_fiber_length: ArrayLike | None = None,
                 initial_activation: ArrayLike | None = None, *,
                 initialization: Literal["first_order", "second_order"] = "second_order",
                 max_step: float = 1e-3) -> MuscleSimulation:
        """Activation dynamics (Eq 5.1) and contraction dynamics in the implicit form (Eq 5.4)
        with the short-fibre clamp (Eq 5.5), integrated by an L-stable 3-stage SDIRK method of
        order 3 with steps of at most max_step [s] (each stage solves Eq 5.4 for l̃_M).

        time [s]: strictly increasing samples. excitation u in [0, 1] and mt_length l_MT [m]:
        arrays with one row per time sample, shape (n,) or (n, N), linear between samples, or
        callables of t [s]. initial_activation a(t0) in [0, 1]; None: a(t0) = u(t0).
        initial_fiber_length l̃_M(t0) ≥ min_fiber_length; None: Algorithm 5.2.1 (SPEC §5) with
        initialization "first_order" (the isometric equilibrium g = 0, O(ε), as in the thesis)
        or "second_order" (default: Eq 5.4 at the slow-manifold fibre velocity, O(ε²), see
        `_slow_manifold_start`; on the Fig 5.3 benchmark it cuts the tendon-force MSPE on
        [0, 0.2] s from 4e-3 to 8e-7 F_O², docs/musculotendon.md).
        """
        time = np.array(time, float)
        if time.ndim != 1 or time.size < 2 or not np.all(np.isfinite(time)):
            raise InvalidParameterError(f"time must be a finite 1-D array of at least 2 samples, "
                                        f"got shape {time.shape}")
        not_increasing = np.flatnonzero(np.diff(time) <= 0.0)
        if not_increasing.size:
            k = not_increasing[0] + 1
            raise InvalidParameterError(f"time must be strictly increasing: time[{k}] = {time[k]:g}"
                                        f" s ≤ time[{k - 1}] = {time[k - 1]:g} s")
        if not max_step > 0.0:
            raise InvalidParameterError(f"max_step = {max_step!r} s; it must be > 0")
        if initialization not in ("first_order", "second_order"):
            raise InvalidParameterError(f"initialization = {initialization!r}; choose "
                                        f"'first_order' or 'second_order'")
        excitation_at, u = self._signal("excitation", excitation, time)
        mt_length_at, l_mt = self._signal("mt_length", mt_length, time)
        _check_samples("excitation", u, time, ~((u >= 0.0) & (u <= 1.0)), "in [0, 1]")
        _check_samples("mt_length", l_mt, time, ~(l_mt > self.min_mt_length),
                       "longer than the shortest possible musculotendon length", self.min_mt_length)
        if np.any(self.fatigue_rate * (time[-1] - time[0]) >= 1.0):
            raise InvalidParameterError(
                f"fatigue_rate {np.max(self.fatigue_rate):g} 1/s x duration "
                f"{time[-1] - time[0]:g} s must be < 1: the fibre force F_O (1 - fatigue_rate t) "
                f"would vanish")

        if initial_activation is None:
            activation = u[0].copy()
        else:
            activation = self._per_muscle("initial_activation", initial_activation,
                                          lambda x: (x >= 0.0) & (x <= 1.0), "in [0, 1]")
        if initial_fiber_length is not None:
            length = self._per_muscle("initial_fiber_length", initial_fiber_length,
                                      lambda x: x >= self.min_fiber_length,
                                      f"≥ min_fiber_length = max(0.2, sin(alpha_O)) = "
                                      f"{self.min_fiber_length}")
        elif initialization == "first_order":
            length = self._equilibrium(activation, l_mt[0])
        else:
            step = min(max_step, time[1] - time[0])  # l_MT rate: slope over the first step
            length = self._slow_manifold_start(
                activation, self._activation_rate(activation, u[0]), l_mt[0],
                (mt_length_at(time[0] + step) - l_mt[0]) / step)

        out_activation = np.empty_like(u)
        out_length = np.empty_like(u)
        out_velocity = np.empty_like(u)
        out_activation[0], out_length[0] = activation, length
        out_velocity[0] = self._fiber_velocity(length, activation, l_mt[0])
        rate = np.zeros(self.shape)  # d l̃_M / dt [1/s] at the end of the last step
        for k in range(time.size - 1):
            # Steps of at most max_step; the factor keeps round-off from adding a step.
            substeps = int(np.ceil((time[k + 1] - time[k]) / max_step * (1.0 - 1e-12)))
            h = (time[k + 1] - time[k]) / substeps
            for j in range(substeps):
                activation, length, rate = self._step(time[k] + j * h, h, activation, length, rate,
                                                      excitation_at, mt_length_at, time[0])
            out_activation[k + 1], out_length[k + 1] = activation, length
            held = length <= self.min_fiber_length  # clamped: zero velocity, Eq 5.5
            out_velocity[k + 1] = np.where(held, 0.0, self._time_scale * rate)

        return MuscleSimulation(
            time=time, activation=out_activation, fiber_length=out_length,
            fiber_velocity=out_velocity, pennation=np.arcsin(self._sin_pennation / out_length),
            tendon_force=self.max_isometric_force
            * _tendon_fl(self._tendon_length(out_length, l_mt))[0])
