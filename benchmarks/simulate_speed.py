"""Speed and robustness of the muscle-driven six-DOF scenario (SPEC §6; forward.simulate):
the 7.2 s scapular abduction's simulation loop on one core beside a reference implementation
(the package at git revision --reference, by default main before issue 26) in the same run,
alternating, with the largest differences of their results; where a step's time goes; the
`shoulder-mj simulate` command end to end (with --no-plots and with its figures and pages) and
its view.html size; with --periods its real-time factor per control period; with
--control-periods the
results against the control period; with --sweep, the controller's feedback rate λ and the
stability margin against completion, tracking, head translations and the peak contact force.
Prints the tables of benchmarks/README_simulate.md.

Run: python benchmarks/simulate_speed.py [--reference REV] [--periods] [--control-periods]
[--sweep] (about 4 min idle; --periods 3 min more, --control-periods 2 min, --sweep 3 min; needs
git for the reference)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core: no BLAS threads

import argparse  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time as clock  # noqa: E402
from collections import defaultdict  # noqa: E402
from contextlib import contextmanager  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from shoulder_mj.forward import forward_dynamics as forward, tracking
from shoulder_mj.errors import SolverError  # noqa: E402
from shoulder_mj.model.definition import load_model  # noqa: E402
from shoulder_mj.forward.simulate import REPORT_DEG, ScenarioOptions, at_elevations, simulate

PARTS = (  # (class or module, function, label): nested, so the rows overlap
    (forward.ForwardSimulation, "_forward",
     "step start: mj_step1, contact, accelerations (compiled)"),
    (forward.ForwardSimulation, "_drive", "drive: tensions + prescribed joints' torque"),
    (tracking.MuscleTracking, "tensions",
     "  tensions: M, W_g, right-hand side, rotors, active set (compiled; held ones included)"),
    (tracking.MuscleTracking, "_fallback", "    cone rows + ProxSuite (cone only)"),
    (tracking.MuscleTracking, "_proxsuite", "      ProxSuite update and solve"),
    (forward.ForwardSimulation, "_step", "mj_step2 (integration)"),
    (forward.ForwardSimulation, "_record", "record (every 10th step)"),
)
CONTACT = "  contact_wrench (an extra call per step at the same state: cap, elements, capsule)"
"""The contact runs inside the compiled step start; its row is timed by a second evaluation."""

REFERENCE = "45beea3"
"""main before issue 26: ProxSuite every step, the step as issue 16 left it."""

CHILD = """
import os, sys
import numpy as np
from shoulder_mj.model.definition import load_model
from shoulder_mj.forward.simulate import ScenarioOptions, simulate
gh, margin, out = sys.argv[1], None if sys.argv[2] == "none" else float(sys.argv[2]), sys.argv[3]
model = load_model()
simulate(ScenarioOptions(gh=gh, stability_margin=margin, window=(0.0, 0.05)), model)  # compile
run = simulate(ScenarioOptions(gh=gh, stability_margin=margin), model)[gh]
np.savez(out, time=run.result.time, tensions=run.result.tensions,
         hht=run.result.gh_translation, force=run.joint_force, cpu=run.cpu_time, wall=run.wall_time)
"""
"""One scenario run in a fresh process (argv: gh, margin or "none", output .npz), the same code
for the reference tree and this one: only the API both have."""


def reference_tree(revision: str, folder: Path) -> Path:
    """The package at git `revision` of this repository, extracted into `folder`."""
    root = Path(__file__).resolve().parent.parent
    folder.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "-C", str(root), "archive", revision, "shoulder_mj"],
                             check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


def child(tree: Path, gh: str, margin, out: Path, core: int | None, argv=None) -> float:
    """Run CHILD (or the command `argv`) with `tree` first on the path, pinned to `core` (None:
    not pinned) with one BLAS thread; returns the wall time [s] of the whole process."""
    env = dict(os.environ, PYTHONPATH=str(tree), OPENBLAS_NUM_THREADS="1")
    command = argv or [sys.executable, "-c", CHILD, gh, str(margin or "none"), str(out)]
    started = clock.perf_counter()
    pinned = [] if core is None else ["taskset", "-c", str(core)]
    subprocess.run([*pinned, *command], env=env, check=True,
                   capture_output=True, cwd=tree)  # not the caller's folder first on the path
    return clock.perf_counter() - started


def same_run(revision: str, core: int, repeats: int = 2) -> None:
    """The simulation loop of each case, this tree and the reference alternating in fresh
    processes on one core (best of `repeats` by CPU time), and the largest differences of the
    results over the whole scenario."""
    this = Path(__file__).resolve().parent.parent
    load = os.getloadavg()
    print(f"## Same run: this tree beside {revision} (7.2 s scapular abduction, 1 ms steps, "
          f"core {core})\n")
    print(f"Load average before: {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} (2 cores, "
          f"shared); best of {repeats}, alternating; µs per step = the loop's CPU time "
          "(`GHRun.cpu_time`) / 7200.\n")
    print("| model | margin | reference µs/step | this µs/step | ratio | this real-time factor "
          "(CPU) | (wall) | largest tension difference / largest tension | head translation "
          "[µm] | contact force [N] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        reference = reference_tree(revision, folder / "reference")
        for gh, margin, _ in SPEED_CASES:
            best = {}
            for _ in range(repeats):
                for name, tree in (("reference", reference), ("this", this)):
                    out = folder / f"{name}.npz"
                    child(tree, gh, margin, out, core)
                    run = dict(np.load(out))
                    if name not in best or run["cpu"] < best[name]["cpu"]:
                        best[name] = run
            ref, new = best["reference"], best["this"]
            steps = round((new["time"][-1] - new["time"][0]) / 1e-3)
            tension = np.abs(new["tensions"] - ref["tensions"]).max() / np.abs(
                ref["tensions"]).max()
            hht = 1e6 * np.abs(new["hht"] - ref["hht"]).max()
            force = np.abs(np.linalg.norm(new["force"], axis=1)
                           - np.linalg.norm(ref["force"], axis=1)).max()
            print(f"| {gh} | {margin or 'none'} | {1e6 * ref['cpu'] / steps:.0f} | "
                  f"{1e6 * new['cpu'] / steps:.0f} | {ref['cpu'] / new['cpu']:.2f} | "
                  f"{steps * 1e-3 / new['cpu']:.1f} | {steps * 1e-3 / new['wall']:.1f} | "
                  f"{tension:.1e} | {hht:.3f} | {force:.4f} |")
        load = os.getloadavg()
        print(f"\nLoad average after: {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}\n")
        end_to_end(reference, this, folder)


COMMAND = """
import resource, sys
from shoulder_mj.cli.main import main
code = main(sys.argv[2:])
own, forks = (resource.getrusage(who) for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
with open(sys.argv[1], "w") as file:
    file.write(f"{own.ru_utime + own.ru_stime} {forks.ru_utime + forks.ru_stime}")
sys.exit(code)
"""
"""`shoulder-mj <argv[2:]>` in this process; writes to argv[1] the CPU time [s] (user + sys)
of the process itself and of its forked children (the 3-DOF run, the figures)."""


def end_to_end(reference: Path, this: Path, folder: Path, repeats: int = 2) -> None:
    """`shoulder-mj simulate` (both models, 7.2 s) as a user runs it, on both cores, this tree
    and the reference alternating (best of `repeats` by wall time): with --no-plots and with
    its figures and pages (each where the tree has it). Wall time, the CPU time of the whole
    command (with its forked processes) and of its main process alone: the wall time on two
    idle cores is at least the latter (more by what it waits for its forks). A command the
    reference does not have gets a row of dashes."""
    load = os.getloadavg()
    print("### `shoulder-mj simulate` end to end (both cores)\n")
    print(f"Load average before: {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} (2 cores, "
          f"shared); best of {repeats} by wall time, alternating.\n")
    print("| command | wall time [s] | real-time factor (wall) | CPU, whole command [s] | "
          "CPU, main process [s] | real-time factor (main process CPU) | view.html [MB] |")
    print("|---|---|---|---|---|---|---|")
    runs = [(f"{name}, {label}", tree, extra) for label, extra in
            (("--no-plots", ["--no-plots"]), ("figures and pages", []))
            for name, tree in (("reference", reference), ("this tree", this))]
    best: dict[str, tuple[float, float, float]] = {}
    for repeat in range(repeats + 1):  # the first round fills the trees' numba caches
        for label, tree, extra in runs:
            out = folder / label.replace(" ", "_").replace(",", "")
            shutil.rmtree(out, ignore_errors=True)
            times = folder / "cpu.txt"
            argv = [sys.executable, "-c", COMMAND, str(times), "simulate", "--out", str(out),
                    *extra]
            try:
                wall = child(tree, "", None, out, None, argv)
            except subprocess.CalledProcessError:  # e.g. a reference without --no-plots
                continue
            own, forks = map(float, times.read_text().split())
            if repeat and (label not in best or wall < best[label][0]):
                best[label] = (wall, own + forks, own)
    for label, _, _ in runs:
        if label not in best:
            print(f"| {label} | – | – | – | – | – | – |")
            continue
        wall, whole, own = best[label]
        view = folder / label.replace(" ", "_").replace(",", "") / "view.html"
        size = f"{view.stat().st_size / 1e6:.1f}" if view.exists() else "–"
        print(f"| {label} | {wall:.2f} | {7.2 / wall:.2f} | {whole:.2f} | {own:.2f} | "
              f"{7.2 / own:.2f} | {size} |")
    load = os.getloadavg()
    print(f"\nLoad average after: {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}")
    pages = [folder / label.replace(" ", "_").replace(",", "") / "view.html"
             for label, _, extra in runs if not extra]
    old, new = (animation_tracks(page) for page in pages)
    print(f"\nview.html keyframes: {sum(t.size for t, _ in old.values())} (reference) → "
          f"{sum(t.size for t, _ in new.values())}; largest difference of the new tracks' "
          "interpolation from the reference's keyframes: " + ", ".join(
              f"{name} {error:.1e}" for name, error in page_differences(old, new).items()))
    print()


def animation_tracks(page: Path) -> dict:
    """(clip path, track name) -> (key times, values) of the animation in a view.html."""
    import base64
    import re

    import msgpack

    tracks = {}
    for packed in re.findall(r'base64,([A-Za-z0-9+/=]+)"', page.read_text()):
        command = msgpack.unpackb(base64.b64decode(packed), strict_map_key=False)
        if isinstance(command, dict) and command.get("type") == "set_animation":
            for clip in command["animations"]:
                for track in clip["clip"]["tracks"]:
                    tracks[clip["path"], track["name"]] = (
                        np.array([k["time"] for k in track["keys"]], dtype=float),
                        np.array([k["value"] for k in track["keys"]], dtype=float))
    return tracks


def page_differences(old: dict, new: dict) -> dict[str, float]:
    """Per track kind: the largest deviation of `new`'s linear interpolation from `old`'s
    keyframes (the same tracks of the same scene)."""
    worst: dict[str, float] = {}
    for key, (times, values) in old.items():
        new_times, new_values = new[key]
        drawn = np.column_stack([np.interp(times, new_times, column)
                                 for column in new_values.T])
        worst[key[1]] = max(worst.get(key[1], 0.0), float(np.abs(drawn - values).max()))
    return worst


@contextmanager
def timers(totals: dict):
    """Wrap PARTS with CPU-time accumulators (`time.process_time`) for the duration of the
    block, every step through ForwardSimulation's stepwise loop (MuscleTracking.advance off:
    the compiled steps between records have no parts to wrap), and time a second contact
    evaluation after each step start (CONTACT)."""
    originals = [(cls, name, getattr(cls, name)) for cls, name, _ in PARTS]
    advance = tracking.MuscleTracking.advance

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
    start = forward.ForwardSimulation._forward

    def probed(simulation):
        start(simulation)
        if simulation.contact_force is not None:
            arguments = simulation.contact_force.arguments(simulation.data)
            (xmat, xaxis, qpos, qvel, _, _), rest = arguments[0], arguments[1:-1]
            started = clock.process_time()
            forward.contact_wrench(xmat, xaxis, qpos, qvel, *rest)
            totals[CONTACT] += clock.process_time() - started

    forward.ForwardSimulation._forward = probed
    tracking.MuscleTracking.advance = lambda self, simulation, steps: (0, False)
    try:
        yield
    finally:
        for cls, name, method in originals:
            setattr(cls, name, method)
        tracking.MuscleTracking.advance = advance


SPEED_CASES = (  # (model, stability margin, window [s] or None: the whole 7.2 s)
    ("6dof", None, None),  # the default: no cone
    ("6dof", tracking.STABILITY_MARGIN, None),
    ("3dof", None, None),
)


def speed(model, repeats: int = 2, periods=(1e-3, 5e-3, 10e-3)) -> None:
    """Best of `repeats` runs per case: the integration's process CPU time (GHRun.cpu_time;
    other jobs on a shared machine inflate it less than the wall time) and wall time, per
    control period."""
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


def breakdown(model) -> None:
    """Where a step goes at the default control period (CPU time per wrapped part)."""
    for gh, margin, window in SPEED_CASES:
        totals: dict = defaultdict(float)
        options = ScenarioOptions(gh=gh, stability_margin=margin, window=window)
        with timers(totals):
            run = simulate(options, model)[gh]
        steps = round((run.result.time[-1] - run.result.time[0]) / 1e-3)
        print(f"### Where a {gh} step goes, margin {margin or 'none'}, control period "
              f"{1e3 * options.control_period:g} ms (CPU time, every step stepwise; wrappers "
              "add ~1 µs a call)\n")
        print("| part | µs per step |")
        print("|---|---|")
        loop = run.cpu_time - totals[CONTACT]
        print(f"| the whole stepwise loop (GHRun.cpu_time less the extra contact calls) | "
              f"{1e6 * loop / steps:.0f} |")
        for label in [label for _, _, label in PARTS[:1]] + [CONTACT] + [
                label for _, _, label in PARTS[1:]]:
            if totals[label]:
                print(f"| {label} | {1e6 * totals[label] / steps:.1f} |")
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
    parser.add_argument("--reference", default=REFERENCE,
                        help=f"git revision of the reference implementation ({REFERENCE})")
    parser.add_argument("--core", type=int, default=0, help="the core to pin runs to")
    parser.add_argument("--periods", action="store_true",
                        help="also the real-time factor per control period (about 3 min)")
    parser.add_argument("--sweep", action="store_true", help="also sweep λ and the margin")
    parser.add_argument("--control-periods", action="store_true",
                        help="also the results against the control period (about 2 min)")
    parser.add_argument("--end-to-end", action="store_true",
                        help="only the command end to end beside the reference (about 2 min)")
    args = parser.parse_args()
    if args.end_to_end:
        with tempfile.TemporaryDirectory() as folder:
            end_to_end(reference_tree(args.reference, Path(folder) / "reference"),
                       Path(__file__).resolve().parent.parent, Path(folder))
        return
    same_run(args.reference, args.core)
    model = load_model()
    breakdown(model)
    if args.periods:
        speed(model)
    if args.control_periods:
        control_periods(model)
    if args.sweep:
        sweep(model)


if __name__ == "__main__":
    main()
