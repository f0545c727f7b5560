"""Plain-MuJoCo stability of the shipped MJCFs under random controls held 1, 10, 20, 50 and
100 ms (issue 27): seeds failed per hold and file, and each failure's cause (first warning,
|Φ| of TS/AI, GH head beyond its limits, elbow past its stop); first, each file's passive drop
of the arm (the reading every element added for stability is stated against).

    python benchmarks/mjcf_held_controls.py [--seeds 20] [--duration 60] [--jobs 3] \\
        [--files mjcf ...] [--holds 20 50 ...] > benchmarks/mjcf_held_controls.txt
"""

from __future__ import annotations

import argparse
import sys
import time
from multiprocessing import Pool

import mujoco
import numpy as np

from shoulder_mj import model_files
from shoulder_mj.envs.held_controls import SLIDE_EXCESS, held_random_controls

FILES = ("mjcf", "mjcf_gh6", "mjcf_muscles")
HOLDS_MS = (1, 10, 20, 50, 100)


def run(task: tuple[int, str, int, float]):
    """One seed of one hold [ms] on one file (a worker's task); the GH head's excursion beyond
    its limits does not stop the run (the other checks go on), it is judged afterwards."""
    hold, key, seed, duration = task
    m = mujoco.MjModel.from_xml_path(str(model_files()[key]))
    return held_random_controls(m, hold / 1000, seed, duration, slide_excess=float("inf"))


def passive_drop(m: mujoco.MjModel) -> str:
    """From keyframe `rest` with gh_elevation and elbow_flexion at 90°, zero controls, 1 s: the
    humerothoracic elevation (GH to the epicondyles' midpoint against the vertical) and the
    elbow at 0.25 s and 1 s, and the GH head's extremes on its slides over the second."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("rest").id)
    for joint in ("gh_elevation", "elbow_flexion"):
        d.qpos[m.joint(joint).qposadr[0]] = np.pi / 2
    gh, em, el = (m.site(f"landmark_{code}").id for code in ("GH", "EM", "EL"))
    names = {m.joint(i).name for i in range(m.njnt)}
    slides = [m.joint(n).qposadr[0] for n in ("gh_tx", "gh_ty", "gh_tz") if n in names]
    low, high = np.zeros(len(slides)), np.zeros(len(slides))
    readings = []
    for k in range(1, 1001):
        mujoco.mj_step(m, d)
        low, high = np.minimum(low, d.qpos[slides]), np.maximum(high, d.qpos[slides])
        if k in (250, 1000):
            arm = (d.site_xpos[em] + d.site_xpos[el]) / 2 - d.site_xpos[gh]
            readings += [np.degrees(np.arccos(-arm[2] / np.linalg.norm(arm))),
                         np.degrees(d.qpos[m.joint("elbow_flexion").qposadr[0]])]
    text = ("elevation {:.3f}°, elbow {:.2f}° at 0.25 s; {:.3f}°, {:.2f}° at 1 s"
            .format(*readings))
    if slides:
        text += (f"; head over 1 s {np.round(low * 1e3, 2).tolist()} to "
                 f"{np.round(high * 1e3, 2).tolist()} mm (gh_tx, ty, tz)")
    return text


def failure(outcome) -> str | None:
    """What failed first, or the GH head beyond SLIDE_EXCESS past its limits, or None."""
    if outcome.failure:
        return outcome.failure
    if outcome.max_slide_excess > SLIDE_EXCESS:
        return f"GH head up to {outcome.max_slide_excess * 1e3:.1f} mm beyond its limits"
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--duration", type=float, default=60.0, help="[s] per seed")
    parser.add_argument("--files", nargs="*", default=list(FILES), choices=FILES)
    parser.add_argument("--holds", nargs="*", type=int, default=list(HOLDS_MS), help="[ms]")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes")
    args = parser.parse_args()
    print(f"{args.seeds} seeds x {args.duration:g} s per hold and file, MuJoCo "
          f"{mujoco.__version__}; cell = seeds failed (largest |Φ|, GH head beyond limits "
          f"[mm], past a stop [deg] over the runs); a failure: a MuJoCo warning, |Φ| > 0.05, "
          f"the GH head > {SLIDE_EXCESS * 1e3:g} mm beyond its limits, > 15 deg past a stop")
    print("passive drop (90° elevation, elbow 90°, zero controls):")
    for key in args.files:
        print(f"  {key}: "
              + passive_drop(mujoco.MjModel.from_xml_path(str(model_files()[key]))))
    print("| hold [ms] | " + " | ".join(args.files) + " |")
    print("|---|" + "---|" * len(args.files))
    failures = []
    start = time.perf_counter()
    tasks = [(hold, key, seed, args.duration) for hold in args.holds for key in args.files
             for seed in range(args.seeds)]
    results = {}
    with Pool(args.jobs) as pool:
        for task, outcome in zip(tasks, pool.imap(run, tasks)):
            results[task] = outcome
            print(f"  {task[1]} hold {task[0]} ms seed {task[2]}: {failure(outcome)} "
                  f"({outcome.max_phi:.3f}, {outcome.max_slide_excess * 1e3:.1f}, "
                  f"{outcome.max_stop_overshoot * 57.29578:.1f})", file=sys.stderr, flush=True)
    for hold in args.holds:
        cells = []
        for key in args.files:
            runs = [results[hold, key, seed, args.duration] for seed in range(args.seeds)]
            failed = [(s, r) for s, r in enumerate(runs) if failure(r)]
            failures += [(hold, key, s, r) for s, r in failed]
            cells.append(f"{len(failed)} / {args.seeds} ({max(r.max_phi for r in runs):.3f}, "
                         f"{max(r.max_slide_excess for r in runs) * 1e3:.1f}, "
                         f"{max(r.max_stop_overshoot for r in runs) * 57.29578:.1f})")
        print(f"| {hold} | " + " | ".join(cells) + " |", flush=True)
    print(f"\nfailures ({time.perf_counter() - start:.0f} s wall in all):")
    for hold, key, seed, outcome in failures:
        print(f"  {key} hold {hold} ms seed {seed}: {failure(outcome)} (run ended at "
              f"{outcome.time:.3f} s)")


if __name__ == "__main__":
    main()
