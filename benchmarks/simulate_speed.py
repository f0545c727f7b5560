"""Speed and robustness of the muscle-driven six-DOF scenario (SPEC §6; forward.simulate):
the 7.2 s scapular abduction end to end, its real-time factor on one core per control period
and where a step's time goes; with --control-periods the results against the control period;
with --sweep, the controller's feedback rate λ and the stability margin against
completion, tracking, head translations and the peak contact force. Prints the tables of
benchmarks/README_simulate.md.

Run: python benchmarks/simulate_speed.py [--control-periods] [--sweep]
(about 2 min; --control-periods 2 min more, --sweep 3 min more)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core: no BLAS threads

import argparse  # noqa: E402
import time as clock  # noqa: E402
from collections import defaultdict  # noqa: E402
from contextlib import contextmanager  # noqa: E402

import numpy as np  # noqa: E402

from shoulder_mj.forward import forward_dynamics as forward, tracking
from shoulder_mj.dynamics import joint_reaction  # noqa: E402
from shoulder_mj.errors import SolverError  # noqa: E402
from shoulder_mj.model.definition import load_model  # noqa: E402
from shoulder_mj.forward.simulate import REPORT_DEG, ScenarioOptions, at_elevations, simulate

PARTS = (  # (class or module, function, label): nested, so the rows overlap
    (forward.ForwardSimulation, "_forward", "step start: mj_step1, contact, accelerations"),
    (forward.ContactForce, "apply", "  contact (glenoid state, evaluate, mj_applyFT)"),
    (forward, "contact_wrench", "    contact_wrench (compiled: state, cap, elements, capsule)"),
    (forward.ForwardSimulation, "_drive", "drive: controller + prescribed computed torque"),
    (tracking.MuscleTracking, "tensions", "  MuscleTracking.tensions (held ones included)"),
    (tracking.MuscleTracking, "_accelerations", "    Eq 3.12 feedback accelerations"),
    (tracking.MuscleTracking, "_equality", "    equations of motion: W_g, M11 v + L_r"),
    (tracking.MuscleTracking, "_arm_load", "    arm load F_arm (cone only)"),
    (tracking.MuscleTracking, "strings_on_arm", "    strings on the arm U (cone only)"),
    (joint_reaction.ArmStringForces, "__call__", "      ArmStringForces (3-DOF only)"),
    (tracking.MuscleTracking, "_solve", "    row transform + ProxSuite update/solve"),
    (forward.ForwardSimulation, "_step", "mj_step2 (integration)"),
    (forward.ForwardSimulation, "_record", "record (every 10th step)"),
)


@contextmanager
def timers(totals: dict):
    """Wrap PARTS with CPU-time accumulators (`time.process_time`) for the duration of the
    block."""
    originals = [(cls, name, getattr(cls, name)) for cls, name, _ in PARTS]

    def wrap(method, label):
        def timed(*args, **kwargs):
            started = clock.process_time()
            try:
                return method(*args, **kwargs)
            finally:
                totals[label] += clock.process_time() - started
        return timed

    for (cls, name, method), (_, _, label) in zip(originals, PARTS):
        setattr(cls, name, wrap(method, label))
    try:
        yield
    finally:
        for cls, name, method in originals:
            setattr(cls, name, method)


SPEED_CASES = (  # (model, stability margin, window [s] or None: the whole 7.2 s)
    ("6dof", None, None),  # the default: no cone
    ("6dof", tracking.STABILITY_MARGIN, None),
    ("3dof", None, None),
)


def speed(model, repeats: int = 2, periods=(1e-3, 5e-3, 10e-3)) -> None:
    """Best of `repeats` runs per case: the integration's process CPU time (GHRun.cpu_time;
    other jobs on a shared machine inflate it less than the wall time) and wall time, per
    control period; then where a step goes at the default control period."""
    load = os.getloadavg()
    print("## End to end, 7.2 s scapular abduction, 1 ms steps, one core\n")
    print(f"Load average before: {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} (2 cores); best "
          f"of {repeats}.\n")
    print("| model | margin | span [s] | control period [ms] | µs per step (CPU) | real-time "
          "factor (CPU) | real-time factor (wall) | simulate() CPU time [s] | QP solves, "
          "iterations mean / max |")
    print("|---|---|---|---|---|---|---|---|---|")
    for gh, margin, window in SPEED_CASES:
        for period in periods:
            best, whole = None, np.inf
            for _ in range(repeats):
                started = clock.process_time()
                run = simulate(ScenarioOptions(gh=gh, stability_margin=margin, window=window,
                                               control_period=period), model)[gh]
                whole = min(whole, clock.process_time() - started)
                best = run if best is None or run.cpu_time < best.cpu_time else best
            stats, span = best.statistics, best.result.time[-1] - best.result.time[0]
            print(f"| {gh} | {margin or 'none'} | {best.result.time[0]:g}–"
                  f"{best.result.time[-1]:g} | {1e3 * period:g} | "
                  f"{1e6 * best.cpu_time / round(span / 1e-3):.0f} | "
                  f"{best.cpu_real_time_factor:.2f} | {best.real_time_factor:.2f} | {whole:.2f} "
                  f"| {stats.solves}, {stats.iterations / stats.solves:.1f} / "
                  f"{stats.max_iterations} |")
    load = os.getloadavg()
    print(f"\nLoad average after: {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}\n")
    for gh, margin, window in SPEED_CASES:
        totals: dict = defaultdict(float)
        options = ScenarioOptions(gh=gh, stability_margin=margin, window=window)
        with timers(totals):
            run = simulate(options, model)[gh]
        steps = round((run.result.time[-1] - run.result.time[0]) / 1e-3)
        print(f"### Where a {gh} step goes, margin {margin or 'none'}, control period "
              f"{1e3 * options.control_period:g} ms (CPU time; wrappers add ~1 µs a call)\n")
        print("| part | µs per step |")
        print("|---|---|")
        for _, _, label in PARTS:
            if totals[label]:
                print(f"| {label} | {1e6 * totals[label] / steps:.0f} |")
        print()


def six_dof_run(options: ScenarioOptions, model):
    """The scenario's six-DOF run, or None and where its QP failed (for a table cell)."""
    try:
        return simulate(options, model)["6dof"], ""
    except SolverError as exc:
        reached = "" if exc.partial is None else f" at t = {exc.partial.time[-1]:.2f} s"
        return None, f"no: QP failed{reached}"


def sweep(model) -> None:
    print("## Feedback rate λ and stability margin (six-DOF, 7.2 s abduction)\n")
    print("| λ [1/s] | margin | completed | max coordinate error [rad] | max orientation "
          "error [rad] | HHT range IS / PA / ML [mm] | peak contact force [N] |")
    print("|---|---|---|---|---|---|---|")
    cases = [(rate, tracking.STABILITY_MARGIN) for rate in (2.0, 4.0, 6.0, 8.0, 10.0, 15.0)]
    cases += [(tracking.TRACKING_RATE, margin) for margin in (0.1, 0.2, 0.25, 0.3)]
    for rate, margin in cases:
        options = ScenarioOptions(gh="6dof", tracking_rate=rate, stability_margin=margin)
        run, failure = six_dof_run(options, model)
        if run is None:
            print(f"| {rate:g} | {margin:g} | {failure} | | | | |")
            continue
        hht = np.ptp(run.result.gh_translation, axis=0) * 1e3
        growth = np.abs(np.diff(run.result.gh_translation, axis=0)).max() * 1e3
        completed = "yes" if growth < 0.5 else f"yes, head jumps {growth:.1f} mm"
        print(f"| {rate:g} | {margin:g} | {completed} | {np.abs(run.tracking_error).max():.1e} | "
              f"{run.orientation_error.max():.1e} | {hht[0]:.2f} / {hht[1]:.2f} / {hht[2]:.2f} |"
              f" {np.linalg.norm(run.joint_force, axis=1).max():.0f} |")


def control_periods(model, periods=(1e-3, 2e-3, 5e-3, 10e-3)) -> None:
    """The muscle controller solved every 1, 2, 5, 10 ms (zero-order hold in between): the
    six-DOF scenario's results and CPU time, without the cone (the default) and with the cone
    0.15."""
    print("## Control period (six-DOF, 7.2 s abduction, tensions held between solves)\n")
    print("| control period [ms] | margin | completed | HHT range IS / PA / ML [mm] | contact "
          "force at 30/60/90/120/150° [N] | peak contact force [N] | max orientation error "
          "[rad] | simulate() CPU time [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for margin in (None, tracking.STABILITY_MARGIN):
        for period in periods:
            options = ScenarioOptions(gh="6dof", stability_margin=margin,
                                      control_period=period)
            started = clock.process_time()
            label = f"| {1e3 * period:g} | {margin or 'none'} |"
            run, failure = six_dof_run(options, model)
            if run is None:
                print(f"{label} {failure} | | | | | {clock.process_time() - started:.2f} |")
                continue
            cpu = clock.process_time() - started
            hht = np.ptp(run.result.gh_translation, axis=0) * 1e3
            force = np.linalg.norm(run.joint_force, axis=1)
            at = at_elevations(run, force, REPORT_DEG)
            forces = " / ".join("–" if f is None else f"{f:.0f}" for f in at.values())
            print(f"{label} yes | {hht[0]:.2f} / {hht[1]:.2f} / {hht[2]:.2f} | {forces} | "
                  f"{force.max():.0f} | {run.orientation_error.max():.1e} | {cpu:.2f} |")
    print()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sweep", action="store_true", help="also sweep λ and the margin")
    parser.add_argument("--control-periods", action="store_true",
                        help="also the results against the control period (about 2 min)")
    args = parser.parse_args()
    model = load_model()
    speed(model)
    if args.control_periods:
        control_periods(model)
    if args.sweep:
        sweep(model)


if __name__ == "__main__":
    main()
