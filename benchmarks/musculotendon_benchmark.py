"""Hill-type model benchmarks (SPEC §5): the Fig 5.3 initialisation study, the rat soleus case and
the cost of 42 muscles x 1000 samples. Prints the tables of benchmarks/README_musculotendon.md and
writes benchmarks/figures/fig5_3_initialisation.png.

Run: python benchmarks/musculotendon_benchmark.py
"""

import time as clock
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from shoulder_mj.dynamics.musculotendon import HillMuscle  # noqa: E402

FIGURE = Path(__file__).parent / "figures" / "fig5_3_initialisation.png"
SAMPLE = 1e-3  # [s], 1 kHz (EMG rate)
NAIVE_STARTS = (0.6, 0.8, 1.0, 1.2, 1.4)
# Fig 5.3 (SPEC §5): F_O = 1 N, l_MO = 2 cm, v_MO = 11 cm/s, alpha_O = 30°, l_TS = 10 cm, u = 1.
FIG_5_3 = dict(max_isometric_force=1.0, optimal_fiber_length=0.02, max_contraction_velocity=0.11,
               tendon_slack_length=0.10, pennation_at_optimal=np.radians(30.0))
# Rat soleus (SPEC §5, thesis 5.3): tau_deact, l_MO = l_TS from the experiment, the rest identified.
RAT_SOLEUS = dict(max_isometric_force=1.79, optimal_fiber_length=0.0171,
                  max_contraction_velocity=0.06, tendon_slack_length=0.0171,
                  pennation_at_optimal=np.radians(6.59), activation_time=0.0222,
                  deactivation_time=0.040)


def full(value: float) -> Callable[[float], float]:
    """Constant excitation u(t) = value."""
    return lambda t: value


def fig_5_3_length(t: float) -> float:
    """l_MT(t) = l_TS + l_MO cos(alpha_O) + l_MO sin(2 pi t) [m] (SPEC §5)."""
    return 0.10 + 0.02 * np.cos(np.radians(30.0)) + 0.02 * np.sin(2.0 * np.pi * t)


def mspe(force: np.ndarray, central: np.ndarray, window: np.ndarray) -> float:
    """Mean squared prediction error over the samples in window (thesis Eq 5.9), in F_O²."""
    return float(np.mean((force[window] - central[window]) ** 2))


def fig_5_3_study() -> tuple[list[tuple], dict]:
    """Runs from both initialisations and from the naive starts against the central solution:
    the periodic steady state, the last of six simulated periods."""
    muscle = HillMuscle(**FIG_5_3)
    periods = muscle.simulate(np.arange(0.0, 6.0 + SAMPLE / 2, SAMPLE), full(1.0), fig_5_3_length)
    n = round(1.0 / SAMPLE)
    central = periods.tendon_force[-n - 1:]
    periodicity = np.max(np.abs(periods.tendon_force[-2 * n - 1:-n] - central))
    time = np.arange(0.0, 1.0 + SAMPLE / 2, SAMPLE)
    runs = {name: muscle.simulate(time, full(1.0), fig_5_3_length, initialization=name)
            for name in ("first_order", "second_order")}
    naive = HillMuscle(**{k: np.full(len(NAIVE_STARTS), v) for k, v in FIG_5_3.items()}).simulate(
        time, full(1.0), fig_5_3_length, initial_fiber_length=NAIVE_STARTS)
    early = time <= 0.2 + 1e-9
    whole = np.ones_like(early)
    forces = {name: run.tendon_force for name, run in runs.items()}
    lengths = {name: run.fiber_length for name, run in runs.items()}
    for k, start in enumerate(NAIVE_STARTS):
        forces[f"naive {start}"] = naive.tendon_force[:, k]
        lengths[f"naive {start}"] = naive.fiber_length[:, k]
    reference = mspe(forces["second_order"], central, early)
    rows = [(name, lengths[name][0], mspe(force, central, early), mspe(force, central, whole),
             np.max(np.abs(force - central)), mspe(force, central, early) / reference)
            for name, force in forces.items()]
    plot = dict(time=time, forces=forces, lengths=lengths, central_force=central,
                central_length=periods.fiber_length[-n - 1:], periodicity=periodicity)
    return rows, plot


def rat_soleus_study() -> list[tuple]:
    """Rat soleus, u = 1, l_MT = l_TS + l_MO cos(alpha_O) ± 1 mm at 1 Hz, starting moving (sine)
    or at rest (cosine); central solution: the run started 2 s earlier."""
    muscle = HillMuscle(**RAT_SOLEUS)
    rest = 0.0171 * (1.0 + np.cos(np.radians(6.59)))
    shapes = {"sine": lambda t: rest + 1e-3 * np.sin(2.0 * np.pi * t),
              "cosine": lambda t: rest - 1e-3 * np.cos(2.0 * np.pi * t)}
    time = np.arange(0.0, 1.0 + SAMPLE / 2, SAMPLE)
    early = time <= 0.2 + 1e-9
    rows = []
    for shape, length in shapes.items():
        earlier = np.arange(-2.0, 1.0 + SAMPLE / 2, SAMPLE)
        central = muscle.simulate(earlier, full(1.0), length).tendon_force[-time.size:] / 1.79
        for name in ("first_order", "second_order"):
            run = muscle.simulate(time, full(1.0), length, initialization=name)
            force = run.tendon_force / 1.79
            rows.append((shape, name, np.max(np.abs(force - central)), mspe(force, central, early)))
    return rows


def many_muscles_study(n_muscles: int = 42, n_samples: int = 1000) -> dict:
    """Wall time of one vectorised call for n_muscles x n_samples (1 kHz) with sampled inputs,
    and both initialisations against the run started 2 s earlier (smooth random inputs), given
    that run's a(t0) so that only the contraction dynamics' start differs."""
    rng = np.random.default_rng(42)
    optimal = rng.uniform(0.04, 0.20, n_muscles)
    slack = rng.uniform(0.02, 0.30, n_muscles)
    pennation = np.radians(rng.uniform(0.0, 30.0, n_muscles))
    muscles = HillMuscle(rng.uniform(50.0, 1500.0, n_muscles), optimal, 10.0 * optimal, slack,
                         pennation)
    frequency = rng.uniform(0.5, 2.0, (2, n_muscles))
    phase = rng.uniform(0.0, 2.0 * np.pi, (2, n_muscles))

    def excitation(t):
        return 0.5 + 0.4 * np.sin(2.0 * np.pi * frequency[0] * t + phase[0])

    def length(t):
        return 1.01 * slack + optimal * np.cos(pennation) * (
            1.0 + 0.15 * np.sin(2.0 * np.pi * frequency[1] * t + phase[1]))
    time = np.arange(n_samples) * SAMPLE
    sampled_u = np.array([excitation(t) for t in time])
    sampled_l = np.array([length(t) for t in time])
    seconds = []
    for _ in range(3):
        start = clock.perf_counter()
        muscles.simulate(time, sampled_u, sampled_l)
        seconds.append(clock.perf_counter() - start)
    earlier = np.arange(-2000, n_samples) * SAMPLE
    central = muscles.simulate(earlier, excitation, length)
    errors = {}
    for name in ("first_order", "second_order"):
        force = muscles.simulate(time, excitation, length, initialization=name,
                                 initial_activation=central.activation[-n_samples]).tendon_force
        deviation = np.abs(force - central.tendon_force[-n_samples:])
        errors[name] = np.max(deviation / muscles.max_isometric_force, axis=0)
    return dict(seconds=min(seconds), errors=errors, n_muscles=n_muscles, n_samples=n_samples)


def plot_fig_5_3(plot: dict) -> None:
    """Fig 5.3 layout, (a) l̃_M(t) and (b) F_T(t): the first period and its first 0.15 s."""
    figure, axes = plt.subplots(2, 2, figsize=(10.0, 6.5), sharex="col",
                                gridspec_kw=dict(width_ratios=(2, 1)))
    time = plot["time"]
    styles = {"first_order": ("tab:blue", "--", "initialised, first order (Alg. 5.2.1)"),
              "second_order": ("tab:red", ":", "initialised, second order (default)")}
    for top, bottom in axes.T:
        for name in plot["forces"]:
            if name.startswith("naive"):
                top.plot(time, plot["lengths"][name], color="0.65", lw=1.0)
                bottom.plot(time, plot["forces"][name], color="0.65", lw=1.0)
        top.plot(time, plot["central_length"], color="k", lw=2.0, label="central solution")
        bottom.plot(time, plot["central_force"], color="k", lw=2.0)
        for name, (colour, line, label) in styles.items():
            top.plot(time, plot["lengths"][name], color=colour, ls=line, lw=1.8, label=label)
            bottom.plot(time, plot["forces"][name], color=colour, ls=line, lw=1.8)
        bottom.set_ylim(-0.1, 2.5)
        bottom.set_xlabel("time [s]")
    axes[0, 0].plot([], [], color="0.65", label="naive l̃_M(t0) = 0.6 ... 1.4")
    axes[0, 0].legend(fontsize=8)
    axes[0, 0].set_ylabel("(a) normalised fibre length l̃_M")
    axes[1, 0].set_ylabel("(b) tendon force F_T [N] (F_O = 1 N)")
    axes[1, 1].set_xlim(0.0, 0.15)
    axes[0, 1].set_title("first 0.15 s", fontsize=9)
    axes[1, 1].text(0.004, 2.3, "l̃_M(t0) = 0.6: 22.6 N at t0", fontsize=8)
    figure.suptitle("Fig 5.3 benchmark: effect of l̃_M(t0) on the response (u = 1)")
    figure.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(FIGURE, dpi=130)


def main() -> None:
    rows, plot = fig_5_3_study()
    print("Fig 5.3 benchmark: tendon-force error against the central solution (F_O = 1 N),")
    print(f"1 kHz samples; central = 6th simulated period "
          f"(periodicity {plot['periodicity']:.1e} N)")
    print("| start | l̃_M(t0) | MSPE [0, 0.2] s (F_O²) | MSPE [0, 1] s (F_O²) | max abs error "
          "(F_O) | MSPE [0, 0.2] / second order |")
    print("|---|---|---|---|---|---|")
    for name, start, early, whole, worst, ratio in rows:
        print(f"| {name} | {start:.4f} | {early:.2e} | {whole:.2e} | {worst:.2e} | {ratio:.3g} |")
    print(f"central solution l̃_M(t0) = {plot['central_length'][0]:.4f}")
    plot_fig_5_3(plot)
    print(f"figure: {FIGURE}")

    print("\nRat soleus (u = 1, ±1 mm at 1 Hz): error against the central solution")
    print("| l_MT shape | initialisation | max abs error (F_O) | MSPE [0, 0.2] s (F_O²) |")
    print("|---|---|---|---|")
    for shape, name, worst, early in rat_soleus_study():
        print(f"| {shape} | {name} | {worst:.2e} | {early:.2e} |")

    many = many_muscles_study()
    print(f"\n{many['n_muscles']} muscles x {many['n_samples']} samples (1 kHz, 1 ms steps), one "
          f"vectorised call: {many['seconds']:.2f} s (best of 3), "
          f"{1e6 * many['seconds'] / (many['n_muscles'] * many['n_samples']):.1f} µs per "
          f"muscle-sample")
    for name, error in many["errors"].items():
        print(f"  {name}: max tendon-force error vs central over the muscles: median "
              f"{np.median(error):.2e} F_O, worst {np.max(error):.2e} F_O")


if __name__ == "__main__":
    main()
