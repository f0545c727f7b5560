"""`shoulder-mj batch plan.toml --out DIR` (docs/batch.md): every case of a plan (batch_plan.py)
in its own worker process through the runner, its commands' files in DIR/<case>/<step>, and
DIR/summary.csv (and .parquet with pyarrow): one row per case and step with the figures of the
step's outputs; a population also gets DIR/population.png."""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

from shoulder_mj.cli.common import EXIT_INTERRUPTED, number
from shoulder_mj.io.progress import progress_bar
from shoulder_mj.workflows.runner import Outcome, Task, run_tasks

if TYPE_CHECKING:  # batch_plan loads numpy and the model: imported when the command runs
    from shoulder_mj.cli.batch_plan import Case, Plan

SUMMARY_CSV = "summary.csv"
SUMMARY_PARQUET = "summary.parquet"
POPULATION_FIGURE = "population.png"
PEAK_COLUMNS = ("jrf_peak_n", "6dof.peak_joint_force_n", "3dof.peak_joint_force_n")
EXIT_FAILED = 1


def case_task(case: Case, out: Path) -> Task:
    """The runner's task for a case: its command lines run by cli.main.run_commands in one
    worker process, which first writes a population case's subject.toml; its record (the
    command lines and the inputs' sha256) is what a later run compares to skip it."""
    from shoulder_mj.cli.batch_plan import digest, subject_text

    folder = out / case.name
    written = {} if case.subject is None else {
        str(folder / "subject.toml"): subject_text(case.subject)}
    inputs = {str(p): digest(p) for p in case.inputs if str(p) not in written}
    inputs.update({p: hashlib.sha256(text.encode("utf-8")).hexdigest()
                   for p, text in written.items()})
    commands = [(step, list(argv)) for step, argv, _ in case.commands]
    record = {"commands": [argv for _, argv in commands], "inputs": inputs}
    # named, not imported: cli.main registers this command
    return Task(case.name, "shoulder_mj.cli.main:run_commands", (commands, written), folder,
                record)


def run_batch(plan: Plan, out: Path, jobs: int | None = None, dask: str | None = None,
              progress=None) -> list[Outcome]:
    """Run the plan's cases not finished before; one Outcome per case. Nothing is written
    before the runner starts (a --dask scheduler that cannot be reached leaves no folder)."""
    return run_tasks([case_task(c, out) for c in plan.cases], jobs, dask, progress)


def _flat(table: dict, prefix: str = "") -> dict:
    """A summary.json as flat columns: nested keys joined by '.', lists of failures counted,
    other lists left out."""
    row = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            row.update(_flat(value, f"{name}."))
        elif isinstance(value, list):
            if key.startswith("failed"):
                row[name] = len(value)
        else:
            row[name] = value
    return row


def step_figures(step: str, target: Path) -> dict:
    """The figures of one step's outputs: summary.json of analyze and simulate; for ik, the
    frames and the RMS marker residual [mm] per marker and over all of them."""
    from shoulder_mj.io.storage import read_storage

    if step == "ik":
        residuals = target.with_name(target.stem + "_residuals.sto")
        if not residuals.is_file():
            return {}
        storage = read_storage(residuals)
        data = storage.data[:, 1:]
        row = {"frames": data.shape[0],
               "marker_rms_mm": 1e3 * math.sqrt(float((data ** 2).mean()))}
        row.update({f"rms_{name}_mm": 1e3 * math.sqrt(float((data[:, k] ** 2).mean()))
                    for k, name in enumerate(storage.columns[1:])})
        return row
    summary = target / "summary.json"
    if not summary.is_file():
        return {}
    return _flat(json.loads(summary.read_text(encoding="utf-8")))


def step_statuses(case: Case, outcome: Outcome) -> list[tuple[str, str]]:
    """(status, error) of each step: a failed case's error names its step ("analyze: ..."); the
    steps before it are done, those after it not run. Otherwise every step has the case's."""
    steps = [step for step, _, _ in case.commands]
    failing = next((k for k, step in enumerate(steps) if outcome.status == "failed"
                    and outcome.error.startswith(f"{step}: ")), None)
    if failing is None:
        return [(outcome.status, outcome.error)] * len(steps)
    return [("done", "")] * failing + [("failed", outcome.error)] \
        + [("not run", "")] * (len(steps) - failing - 1)


def summary_rows(plan: Plan, outcomes: list[Outcome]) -> list[dict]:
    """One row per case and step: the case's values, the step's status and error, its case's
    worker wall and CPU time [s] and peak memory [MB], and the step's figures."""
    rows = []
    for case, outcome in zip(plan.cases, outcomes):
        for (step, _, target), (status, error) in zip(case.commands,
                                                      step_statuses(case, outcome)):
            rows.append({"case": case.name, "step": step, **case.values,
                         "status": status, "error": error,
                         "case_wall_s": outcome.wall_s, "case_cpu_s": outcome.cpu_s,
                         "case_peak_rss_mb": outcome.peak_rss_mb,
                         **step_figures(step, target)})
    return rows


def write_summary(plan: Plan, rows: list[dict], out: Path) -> list[Path]:
    """summary.csv, summary.parquet (when pyarrow is installed) and, for a population,
    population.png; returns their paths."""
    columns = list(dict.fromkeys(k for row in rows for k in row))
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / SUMMARY_CSV]
    temporary = out / f".{SUMMARY_CSV}.{os.getpid()}"
    with temporary.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, restval="")
        writer.writeheader()
        writer.writerows([{k: _cell(v) for k, v in row.items()} for row in rows])
    os.replace(temporary, paths[0])
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        pass
    else:
        table = pa.Table.from_pylist([{c: row.get(c) for c in columns} for row in rows])
        pq.write_table(table, out / SUMMARY_PARQUET)
        paths.append(out / SUMMARY_PARQUET)
    if plan.parameters:
        figure = population_figure(plan, rows, out / POPULATION_FIGURE)
        if figure is not None:
            paths.append(figure)
    return paths


def _cell(value):
    return format(value, ".10g") if isinstance(value, float) else value


def population_figure(plan: Plan, rows: list[dict], path: Path) -> Path | None:
    """The peak GH joint reaction [N] of every case over each varied parameter; None when no
    case has one."""
    from shoulder_mj.io.figures import pyplot, save_figure

    peak = next((c for c in PEAK_COLUMNS if any(_number(r.get(c)) for r in rows)), None)
    if peak is None:
        return None
    plt = pyplot()
    shown = list(plan.parameters)
    fig, axes = plt.subplots(1, len(shown), figsize=(4 * len(shown), 3.6), squeeze=False)
    chosen = [r for r in rows if _number(r.get(peak))]
    for ax, name in zip(axes[0], shown):
        values = [r[name] for r in chosen]
        if all(_number(v) for v in values):
            ax.plot(values, [r[peak] for r in chosen], ".", alpha=0.6)
        else:  # a categorical parameter (gender): one column of points per value
            labels = list(dict.fromkeys(values))
            ax.plot([labels.index(v) for v in values], [r[peak] for r in chosen], ".", alpha=0.6)
            ax.set_xticks(range(len(labels)), labels)
        ax.set_xlabel(name)
        ax.set_ylabel(f"peak GH joint reaction [N] ({peak})")
        ax.grid(alpha=0.3)
    fig.suptitle(f"{len(chosen)} cases of {plan.path.name}", fontsize=9)
    return save_figure(fig, path)


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value)


def cmd_batch(args: argparse.Namespace) -> int:
    from shoulder_mj.cli.batch_plan import read_plan

    out = Path(args.out).resolve()
    plan = read_plan(args.plan, out)
    outcomes = run_batch(plan, out, args.jobs, args.dask, progress_bar("batch"))
    counts = {s: sum(o.status == s for o in outcomes)
              for s in ("done", "skipped", "failed", "interrupted", "not run")}
    for outcome in outcomes:
        if outcome.status == "failed":
            print(f"failed: {outcome.task.name}: {outcome.error}")
    paths = write_summary(plan, summary_rows(plan, outcomes), out)
    print("batch: " + ", ".join(f"{n} {s}" for s, n in counts.items() if n)
          + (" (finished by an earlier run)" if counts["skipped"] else ""))
    for path in paths:
        print(path)
    if counts["interrupted"] or counts["not run"]:
        print("interrupted: the finished cases are kept; run the same command again to go on")
        return EXIT_INTERRUPTED
    return EXIT_FAILED if counts["failed"] else 0


def register(subparsers) -> None:
    """Add `batch` to the `shoulder-mj` sub-commands."""
    p = subparsers.add_parser("batch", help="run the steps of a plan (trials or a population) "
                              "on every core or on a Dask cluster, resumable")
    p.add_argument("plan", help="plan TOML (docs/batch.md)")
    p.add_argument("--out", required=True, help="folder: one folder per case, summary.csv")
    p.add_argument("--jobs", type=number(int, low=1),
                   help="cases at a time (default: every core; with --dask local, its workers)")
    p.add_argument("--dask", metavar="ADDRESS",
                   help="send the cases to a Dask scheduler (tcp://host:8786) or 'local' for a "
                   "LocalCluster; needs the [cluster] extra")
    p.set_defaults(func=cmd_batch, outputs=())
