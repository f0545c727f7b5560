"""`shoulder-mj batch` speed and memory (issue 29): the 12 shared real trials (ik + analyze) on
one worker and on every core, and a population of the scapular-plane abduction on a Dask
LocalCluster; wall time per case, CPU time, peak memory per worker process.

    python benchmarks/batch_speed.py [--trials] [--population N] [--out out/batch_speed]

The trials need ../shared/data/seth2019 (Seth et al. 2019, CC BY 4.0; README there for the
citation); the population needs the [cluster] extra. Results: README_batch.md.
"""

from __future__ import annotations

import argparse
import csv
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# ../shared beside the repository (or beside the folder of its work trees)
DATA = next((p / "shared" / "data" / "seth2019" for p in ROOT.parents
             if (p / "shared" / "data" / "seth2019").is_dir()), ROOT.parent / "shared")
TRIALS = [f"{task}{rep}" for task in ("ABD", "FLX", "SHRUG") for rep in ("02", "03", "22", "23")]
# the chain of docs/real_subject.md on every trial: ik fits the subject to the trial's markers
# (subject = "markers": ik --scale auto) and analyze runs on that subject and ik's motion, with
# reserve torques: on the fitted subject the muscles alone cannot carry some frames (SHRUG22,
# 2 kg: 213 of 480; issue 24)
TRIAL_STEPS = """[steps.ik]
[steps.analyze]
reserves = true
no_plots = true
"""
POPULATION = """motion = "scapular-abduction"
[population]
n = {n}
seed = 29
[population.parameters]
gender = {{ distribution = "choice", values = ["male", "female"] }}
height_m = {{ distribution = "normal", mean = 1.75, sd = 0.08, low = 1.5, high = 2.0 }}
weight_kg = {{ distribution = "normal", mean = 75.0, sd = 12.0, low = 45.0, high = 120.0 }}
[steps.analyze]
no_plots = true
"""


def run(plan: Path, out: Path, *options: str) -> float:
    """Wall time [s] of one `shoulder-mj batch` run into a fresh `out`."""
    shutil.rmtree(out, ignore_errors=True)
    started = time.perf_counter()
    result = subprocess.run([sys.executable, "-m", "shoulder_mj.cli.main", "batch", str(plan),
                             "--out", str(out), *options], capture_output=True, text=True)
    wall = time.perf_counter() - started
    print(result.stdout.strip())
    if result.returncode not in (0, 1):
        sys.exit(f"batch failed ({result.returncode}): {result.stderr.strip()}")
    return wall


def rows(out: Path) -> list[dict]:
    with (out / "summary.csv").open(encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def cases(out: Path) -> dict[str, dict]:
    """One row per case (its first step's row holds the case's timing)."""
    found: dict[str, dict] = {}
    for row in rows(out):
        found.setdefault(row["case"], row)
    return found


def trials(out: Path) -> None:
    cores = len(os.sched_getaffinity(0))
    out.mkdir(parents=True, exist_ok=True)
    mapping = ROOT / "examples" / "marker_sets" / "seth2019.toml"
    plan = out / "trials.toml"
    plan.write_text(TRIAL_STEPS + "".join(
        f'[[trial]]\nmarkers = "{DATA / "markers" / f"{t}.trc"}"\nmapping = "{mapping}"\n'
        f'subject = "markers"\nload_kg = {2.0 if t[-2] == "2" else 0.0}\n' for t in TRIALS),
        encoding="utf-8")
    load = os.getloadavg()
    walls = {jobs: run(plan, out / f"jobs{jobs}", "--jobs", str(jobs)) for jobs in (1, cores)}
    load_after = os.getloadavg()
    print(f"\n12 real trials, ik + analyze; load average {load[0]:.1f} before, "
          f"{load_after[0]:.1f} after (2 cores shared)")
    print("| trial | status (1 / all) | frames | ik marker RMS mm | analyze solved | peak JRF N | "
          "wall s (1 job) | CPU s | peak MB |")
    print("|---|---|---|---|---|---|---|---|---|")
    one, many = cases(out / "jobs1"), cases(out / f"jobs{cores}")
    analyses = {r["case"]: r for r in rows(out / "jobs1") if r["step"] == "analyze"}
    for name, row in one.items():
        a = analyses.get(name, {})
        print(f"| {name} | {row['status']} / {many[name]['status']} | {row.get('frames', '')} | "
              f"{_f(row.get('marker_rms_mm'), '.1f')} | {a.get('solved_frames', '')} | "
              f"{_f(a.get('jrf_peak_n'), '.0f')} | {_f(row['case_wall_s'], '.0f')} | "
              f"{_f(row['case_cpu_s'], '.1f')} | {_f(row['case_peak_rss_mb'], '.0f')} |")
    for jobs in (1, cores):
        table = cases(out / f"jobs{jobs}").values()
        cpu = sum(float(r["case_cpu_s"]) for r in table)
        peak = max(float(r["case_peak_rss_mb"]) for r in table)
        print(f"--jobs {jobs}: wall {walls[jobs]:.0f} s, CPU of the workers {cpu:.0f} s, "
              f"largest worker {peak:.0f} MB")
    print(f"speed-up on {cores} cores: {walls[1] / walls[cores]:.2f} "
          f"(goal >= {0.9 * cores:.1f})")


def population(n: int, out: Path) -> None:
    cores = len(os.sched_getaffinity(0))
    out.mkdir(parents=True, exist_ok=True)
    plan = out / "population.toml"
    plan.write_text(POPULATION.format(n=n), encoding="utf-8")
    load = os.getloadavg()
    wall = run(plan, out / "population", "--dask", "local", "--jobs", str(cores))
    table = list(cases(out / "population").values())
    done = [r for r in table if r["status"] == "done"]
    per_case = [float(r["case_wall_s"]) for r in done]
    cpu = [float(r["case_cpu_s"]) for r in done]
    print(f"\npopulation of {n} on a LocalCluster of {cores} workers; load average "
          f"{load[0]:.1f} before, {os.getloadavg()[0]:.1f} after")
    print(f"{len(done)} done, {len(table) - len(done)} not; batch wall {wall:.0f} s = "
          f"{wall / n:.2f} s per case; worker wall per case median "
          f"{sorted(per_case)[len(per_case) // 2]:.1f} s, CPU per case mean "
          f"{sum(cpu) / len(cpu):.2f} s; largest worker "
          f"{max(float(r['case_peak_rss_mb']) for r in done):.0f} MB")
    print(f"1000 subjects at this rate: {1000 * wall / n / 60:.0f} min; on idle cores (CPU "
          f"time / cores): {1000 * sum(cpu) / len(cpu) / cores / 60:.0f} min")


def _f(text, spec: str) -> str:
    try:
        return format(float(text), spec)
    except (TypeError, ValueError):
        return ""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", action="store_true", help="the 12 real trials")
    parser.add_argument("--population", type=int, metavar="N", help="N subjects on Dask")
    parser.add_argument("--out", default="out/batch_speed")
    args = parser.parse_args()
    if args.trials:
        if not DATA.is_dir():
            sys.exit(f"no {DATA}: the real trials are not here")
        trials(Path(args.out))
    if args.population:
        population(args.population, Path(args.out))


if __name__ == "__main__":
    main()
