"""Many cases, each in its own worker process, on every core or on a Dask cluster (docs/batch.md).

A `Task` names a function (importable as "module:function") and its arguments; `run_tasks` runs
each in a fresh Python process (`python -m shoulder_mj.workflows.runner`) with the BLAS thread
pools pinned to one thread, `--jobs` at a time through a thread pool, or through a Dask
distributed client (the optional `[cluster]` extra), whose workers start the same process. A
task with a `record` (a JSON-ready description of its inputs) and a `folder` writes RECORD_FILE
there when it finishes; a later run skips a task whose record and output files still match. A
failed task gives one line and the others go on; Ctrl-C (or SIGTERM) lets the running tasks
discard their staged outputs and leaves every finished one intact.
"""

from __future__ import annotations

import json
import os
import pickle
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass, field, replace
from importlib import import_module
from pathlib import Path

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.io.forked import usable_cores

WORKER = "shoulder_mj.workflows.runner"  # the worker process: python -m WORKER task.pickle
RECORD_FILE = "shoulder_mj_case.json"
LOG_FILE = "log.txt"
ONE_THREAD = {name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                     "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")}
NO_RESULT = "worker process ended without a result"  # e.g. Ctrl-C during its start-up


@dataclass(frozen=True)
class Task:
    """One case: `function` ("module:function") called with `arguments` in a worker process.
    With a `folder`, the worker's output goes to folder/LOG_FILE and a finished task writes
    folder/RECORD_FILE holding `record` and the files the folder then holds."""

    name: str
    function: str
    arguments: tuple = ()
    folder: Path | None = None
    record: dict | None = None


@dataclass(frozen=True)
class Outcome:
    """What became of a task: status "done", "skipped" (finished by an earlier run), "failed",
    "interrupted" or "not run" (the run was stopped first); the one-line error; wall time [s],
    CPU time [s] and peak resident memory [MB] of its worker process; the function's return
    value (None unless done)."""

    task: Task
    status: str
    error: str = ""
    wall_s: float = float("nan")
    cpu_s: float = float("nan")
    peak_rss_mb: float = float("nan")
    value: object = field(default=None, repr=False)


def _folder_files(folder: Path) -> dict[str, int]:
    """Every file under `folder` but the record and the log, with its size [bytes]."""
    return {str(p.relative_to(folder)): p.stat().st_size for p in sorted(folder.rglob("*"))
            if p.is_file() and p.name not in (RECORD_FILE, LOG_FILE)}


def is_finished(task: Task) -> bool:
    """Whether an earlier run finished `task`: its record file holds the same record and every
    file it listed is still there with its size."""
    if task.folder is None or task.record is None:
        return False
    try:
        saved = json.loads((task.folder / RECORD_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    if not isinstance(saved, dict) or saved.get("record") != task.record:
        return False
    files = saved.get("files")
    if not isinstance(files, dict) or not files:
        return False
    return all((task.folder / name).is_file() and (task.folder / name).stat().st_size == size
               for name, size in files.items())


def _write_record(task: Task) -> None:
    text = json.dumps({"record": task.record, "files": _folder_files(task.folder)}, indent=1)
    temporary = task.folder / f".{RECORD_FILE}.{os.getpid()}"
    temporary.write_text(text + "\n", encoding="utf-8")
    os.replace(temporary, task.folder / RECORD_FILE)


def _one_line(text: str) -> str:
    return " ".join(text.split())


def run_task(task: Task, children: set | None = None) -> Outcome:
    """Run `task` in a fresh worker process and wait for it (on this machine; Dask workers call
    it too). `children` collects the live process while it runs (for interrupting it)."""
    if task.folder is not None:
        task.folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="shoulder_mj_task-") as scratch:
        exchange, answer = Path(scratch) / "task.pickle", Path(scratch) / "result.pickle"
        exchange.write_bytes(pickle.dumps(task))
        log = open(task.folder / LOG_FILE if task.folder else os.devnull, "w", encoding="utf-8")
        started = time.perf_counter()
        with log:
            process = subprocess.Popen([sys.executable, "-m", WORKER, str(exchange), str(answer)],
                                       stdin=subprocess.DEVNULL, stdout=log,
                                       stderr=subprocess.STDOUT, env={**os.environ, **ONE_THREAD})
            if children is not None:
                children.add(process)
            try:
                _, status, usage = os.wait4(process.pid, 0)
            finally:
                if children is not None:
                    children.discard(process)
            process.returncode = os.waitstatus_to_exitcode(status)
        measured = dict(wall_s=time.perf_counter() - started,
                        cpu_s=usage.ru_utime + usage.ru_stime, peak_rss_mb=usage.ru_maxrss / 1024)
        if process.returncode < 0:
            name = signal.Signals(-process.returncode).name
            stopped = "interrupted" if name in ("SIGINT", "SIGTERM") else "failed"
            return Outcome(task, stopped, f"worker process ended by {name}", **measured)
        try:
            kind, payload = pickle.loads(answer.read_bytes())
        except (OSError, EOFError, pickle.UnpicklingError):  # it ended before writing one
            return Outcome(task, "failed", f"{NO_RESULT} (exit code {process.returncode})",
                           **measured)
    if kind == "done":
        return Outcome(task, "done", value=payload, **measured)
    return Outcome(task, kind, payload, **measured)


def _worker(exchange: Path, answer: Path) -> int:
    """The worker process: run the task in `exchange` and write ("done", value), ("failed",
    one line) or ("interrupted", one line) into `answer`."""
    task: Task = pickle.loads(exchange.read_bytes())
    module, _, name = task.function.partition(":")
    try:
        value = getattr(import_module(module), name)(*task.arguments)
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # finished: record it whole
        if task.folder is not None and task.record is not None:
            _write_record(task)
        result = ("done", value)
    except KeyboardInterrupt:
        result = ("interrupted", "interrupted")
    except Exception as exc:  # any failure of one case is reported, the others go on
        traceback.print_exc()
        result = ("failed", _one_line(f"{type(exc).__name__}: {exc}"
                                      if not isinstance(exc, CaseError) else str(exc)))
    answer.write_bytes(pickle.dumps(result))
    return 0


class CaseError(Exception):
    """A case's own failure, reported by its one-line message alone (e.g. a command's error)."""


def run_tasks(tasks: Sequence[Task], jobs: int | None = None, dask: str | None = None,
              progress: Callable[[int, int], None] | None = None) -> list[Outcome]:
    """Run every task not finished before (`is_finished`), `jobs` at a time (default: every
    core), locally or through the Dask scheduler at address `dask` ("local": a LocalCluster of
    `jobs` workers). Returns one Outcome per task, in order; `progress(done, total)` after each.
    Ctrl-C (SIGTERM) stops the run: running tasks end "interrupted", unstarted ones "not run"."""
    names = [t.name for t in tasks]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise InvalidParameterError(f"case names given more than once: {', '.join(repeated)}")
    jobs = jobs or usable_cores()
    outcomes: dict[str, Outcome] = {t.name: Outcome(t, "skipped") for t in tasks
                                    if is_finished(t)}
    pending = [t for t in tasks if t.name not in outcomes]
    report = progress or (lambda done, total: None)
    report(len(outcomes), len(tasks))

    def finished(outcome: Outcome) -> None:
        outcomes[outcome.task.name] = outcome
        report(len(outcomes), len(tasks))

    try:
        if dask is None:
            _run_local(pending, jobs, finished)
        else:
            _run_dask(pending, jobs, dask, finished)
    except KeyboardInterrupt:
        pass
    return [outcomes.get(t.name, Outcome(t, "not run")) for t in tasks]


def _run_local(tasks: Sequence[Task], jobs: int, finished: Callable[[Outcome], None]) -> None:
    children: set[subprocess.Popen] = set()
    with _terminate_as_interrupt(), ThreadPoolExecutor(jobs) as pool:
        futures = {pool.submit(run_task, t, children) for t in tasks}
        try:
            while futures:
                done, futures = wait(futures, timeout=0.5, return_when=FIRST_COMPLETED)
                for future in done:
                    finished(future.result())
        except KeyboardInterrupt:
            for future in futures:
                future.cancel()
            for child in list(children):
                _interrupt(child)
            for future in futures:
                if not future.cancelled():
                    finished(_stopped(future.result()))
            raise


def _stopped(outcome: Outcome) -> Outcome:
    """The outcome of a task that was running when the run was stopped: one whose worker ended
    without a result was stopped with it (Ctrl-C during the worker's start-up, before Python ran
    any of it: exit code 1), not failed."""
    if outcome.status == "failed" and outcome.error.startswith(NO_RESULT):
        return replace(outcome, status="interrupted")
    return outcome


def _interrupt(process: subprocess.Popen) -> None:
    """SIGINT to a worker that run_task waits for. Not Popen.send_signal: it polls first, and a
    poll that reaps a worker which has just exited leaves run_task's wait4 without a child
    (ChildProcessError, the interrupted batch then reported as an error)."""
    try:
        os.kill(process.pid, signal.SIGINT)
    except ProcessLookupError:
        pass


def _run_dask(tasks: Sequence[Task], jobs: int, address: str,
              finished: Callable[[Outcome], None]) -> None:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise InvalidParameterError("--dask needs the optional cluster extra: pip install "
                                    "'shoulder_mj[cluster]'") from None
    cluster = None
    if address == "local":
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                               dashboard_address=None)
    try:
        client = Client(cluster if cluster is not None else address)
    except (OSError, TimeoutError, ValueError) as exc:
        if cluster is not None:
            cluster.close()
        raise InvalidParameterError(f"--dask {address}: cannot reach the scheduler: "
                                    f"{_one_line(str(exc))}") from None
    futures = {client.submit(run_task, t, key=f"shoulder_mj-{t.name}-{id(t)}", pure=False): t
               for t in tasks}
    try:
        with _terminate_as_interrupt():
            for future in as_completed(futures):
                try:
                    finished(future.result())
                except Exception as exc:  # a lost worker, a scheduler that went away
                    finished(Outcome(futures[future], "failed",
                                     _one_line(f"{type(exc).__name__}: {exc}")))
    except KeyboardInterrupt:
        client.cancel(list(futures))
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


class _terminate_as_interrupt:
    """SIGTERM raises KeyboardInterrupt in the main thread while the block runs."""

    def __enter__(self):
        self.previous = None
        if threading.current_thread() is threading.main_thread():
            self.previous = signal.signal(signal.SIGTERM, _raise_interrupt)
        return self

    def __exit__(self, *exc) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGTERM, self.previous)


def _raise_interrupt(*_) -> None:
    raise KeyboardInterrupt


if __name__ == "__main__":  # the worker process; its classes are the package module's
    from shoulder_mj.workflows.runner import _worker as worker

    sys.exit(worker(Path(sys.argv[1]), Path(sys.argv[2])))
