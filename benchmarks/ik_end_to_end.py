"""`shoulder-mj ik` end to end on the 12 real trials of Seth et al. (2019) (issue 24's speed
target: >= 500 frames/s on one core), this tree beside another checkout (the code before a
change) and beside OpenSim 4.6 IK of the subject-scaled TSM, in the same run (data:
../shared/data/seth2019, CC BY 4.0, cite as its README says).

Per trial and tree, a fresh interpreter (PYTHONPATH = the tree) runs the command once on the
test excerpt untimed (imports, numba's cached kernels, matplotlib's fonts: the one-off start,
timed separately) and then, timed by CPU time (process_time) around the command in-process:
`ik TRIAL.trc --mapping/--weights examples/marker_sets/seth2019.toml --scale auto` (the subject
fitted to the trial, every file written: motion, subject, residuals, report, plot) and
`ik ... --subject TRIAL_subject.toml` (that subject given), and in this tree both again with
`--no-plots` (no OUT.png: what a user who skips the figure gets). OpenSim: `real_subject_ik.py`'s
runner (InverseKinematicsTool, the authors' IKSetup_2019.xml), CPU time around tool.run().
Frames/s = the trial's frames / CPU seconds.

Run, one core:
    OPENBLAS_NUM_THREADS=1 taskset -c 0 python benchmarks/ik_end_to_end.py \\
        --before CHECKOUT_OF_MAIN [--opensim /work/venvs/opensim/bin/python] [--data DIR] \
        [TRIAL ...]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import contextlib  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "seth2019"
MARKER_SET = ROOT / "examples" / "marker_sets" / "seth2019.toml"
EXCERPT = ROOT / "tests" / "data" / "seth2019_excerpt" / "ABD02_excerpt.trc"
TRIALS = tuple(f"{task}{rep}" for task in ("ABD", "FLX", "SHRUG") for rep in ("02", "03", "22",
                                                                              "23"))
TARGET = 500.0
"""[frames/s] issue 24."""


def worker(trial: Path, folder: Path, no_plots: bool) -> None:
    """In the tree's interpreter: the start, then both commands timed (and, with ``no_plots``,
    both again with --no-plots); JSON on stdout."""
    start = time.process_time()
    from shoulder_mj.cli.main import main as cli

    def run(argv: list[str]) -> float:
        cpu = time.process_time()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            code = cli(argv)
        if code:
            raise SystemExit(f"{' '.join(argv)}: exit code {code}")
        return time.process_time() - cpu

    common = ["--mapping", str(MARKER_SET), "--weights", str(MARKER_SET)]
    run(["ik", str(EXCERPT), *common, "--scale", "auto", "--out", str(folder / "warm.mot")])
    warm = time.process_time() - start
    fit = ["ik", str(trial), *common, "--scale", "auto", "--out", str(folder / "fit.mot")]
    given = ["ik", str(trial), *common, "--subject", str(folder / "fit_subject.toml"),
             "--out", str(folder / "given.mot")]
    times = {"start": warm, "fit": run(fit), "given": run(given)}
    if no_plots:
        times.update(fit_no_plots=run([*fit, "--no-plots"]),
                     given_no_plots=run([*given, "--no-plots"]))
    print(json.dumps(times))


def ours(tree: Path, trial: Path, no_plots: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "PYTHONPATH": str(tree)}
        done = subprocess.run([sys.executable, __file__, "--worker", str(trial), tmp,
                               *(["--no-plots"] if no_plots else [])],
                              env=env, cwd=tree, capture_output=True, text=True, check=True)
        return json.loads(done.stdout.splitlines()[-1])


def opensim(python: str, trial: str, data: Path) -> float:
    """OpenSim's CPU seconds for the trial (``real_subject_ik.opensim_side``'s runner)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from real_subject_ik import opensim_side

    with tempfile.TemporaryDirectory() as tmp:
        return opensim_side(trial, Path(tmp), data, python)["fps"][0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trials", nargs="*", default=list(TRIALS))
    parser.add_argument("--before", type=Path, help="checkout of the old code (required)")
    parser.add_argument("--opensim", help="python interpreter with opensim 4.6")
    parser.add_argument("--data", type=Path, default=DATA, help=f"the data set (default {DATA})")
    parser.add_argument("--worker", nargs=2, type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--no-plots", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(*args.worker, args.no_plots)
        return
    if args.before is None:
        parser.error("--before CHECKOUT is required")
    from shoulder_mj.io.markers import read_trc

    print(f"# load average at the start: {os.getloadavg()[0]:.1f}")
    print("| trial | frames | --scale auto: before, after, after --no-plots [frames/s] | "
          "subject given: before, after, after --no-plots [frames/s] | OpenSim TSM IK "
          "[frames/s] | start of the interpreter [s CPU]: before, after |")
    print("|---|---|---|---|---|---|")
    keys = ("fit", "given", "fit_no_plots", "given_no_plots")
    totals = {"frames": 0, "before": dict.fromkeys(keys[:2], 0.0),
              "after": dict.fromkeys(keys, 0.0)}
    for name in args.trials:
        trial = args.data / "markers" / f"{name}.trc"
        frames = read_trc(trial).time.size
        before, after = ours(args.before.resolve(), trial, False), ours(ROOT, trial, True)
        other = f"{opensim(args.opensim, name, args.data):.0f}" if args.opensim else "-"
        totals["frames"] += frames
        for side, row in (("before", before), ("after", after)):
            for key in totals[side]:
                totals[side][key] += row[key]
        rate = {side: {key: frames / row[key] for key in totals[side]}
                for side, row in (("before", before), ("after", after))}
        print(f"| {name} | {frames} | {rate['before']['fit']:.0f}, {rate['after']['fit']:.0f}, "
              f"{rate['after']['fit_no_plots']:.0f} | {rate['before']['given']:.0f}, "
              f"{rate['after']['given']:.0f}, {rate['after']['given_no_plots']:.0f} | {other} | "
              f"{before['start']:.1f}, {after['start']:.1f} |", flush=True)
    n = totals["frames"]
    rate = {side: {key: n / value for key, value in totals[side].items()}
            for side in ("before", "after")}
    print(f"| all | {n} | {rate['before']['fit']:.0f}, {rate['after']['fit']:.0f}, "
          f"{rate['after']['fit_no_plots']:.0f} | {rate['before']['given']:.0f}, "
          f"{rate['after']['given']:.0f}, {rate['after']['given_no_plots']:.0f} | | |")
    print(f"\n# load average at the end: {os.getloadavg()[0]:.1f}")
    after = rate["after"]
    print(f"# >= {TARGET:.0f} frames/s (all trials, after): " + "; ".join(
        f"{label} {'met' if after[key] >= TARGET else 'not met'} ({after[key]:.0f})"
        for label, key in (("--scale auto", "fit"), ("--scale auto --no-plots", "fit_no_plots"),
                           ("subject given", "given"),
                           ("subject given --no-plots", "given_no_plots"))))


if __name__ == "__main__":
    main()
