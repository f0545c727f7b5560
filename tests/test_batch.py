"""`shoulder-mj batch` (docs/batch.md): a 4-case population plan on every core and on a Dask
LocalCluster, interrupted half way and resumed, its summary table against each case's own
summary.json; a failing case among others; bad plans stopped with their line."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

from shoulder_mj.cli.batch import step_statuses
from shoulder_mj.cli.batch_plan import Case, PlanError, read_plan
from shoulder_mj.cli.main import main
from shoulder_mj.workflows.runner import RECORD_FILE, WORKER, Outcome, Task

SAMPLES = 11  # frames of the test motion


@pytest.fixture(scope="module")
def motion(tmp_path_factory) -> Path:
    """An 11-frame scapular-plane abduction of the generic model."""
    path = tmp_path_factory.mktemp("motion") / "abduction.mot"
    assert main(["motion", "scapular-abduction", "--samples", str(SAMPLES), "--duration", "1",
                 "--out", str(path)]) == 0
    return path


def population_plan(folder: Path, motion: Path) -> Path:
    """4 cases: two body masses (uniform draws, seed 3) x no load and 2 kg in the hand; the
    mass leaves the bones' geometry, so the one motion file suits every subject."""
    plan = folder / "plan.toml"
    plan.write_text(f"""motion = "{motion}"
strings = 1
[population]
n = 2
seed = 3
[population.parameters]
weight_kg = {{ distribution = "uniform", low = 60, high = 90 }}
load_kg = {{ values = [0.0, 2.0] }}
[steps.analyze]
no_plots = true
""", encoding="utf-8")
    return plan


def read_summary(out: Path) -> list[dict]:
    with (out / "summary.csv").open(encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def batch(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "shoulder_mj.cli.main", "batch", *argv],
                          capture_output=True, text=True)


def check_population_summary(out: Path) -> list[dict]:
    """Every row of summary.csv holds its case's summary.json figures and sampled values."""
    rows = read_summary(out)
    assert [(r["case"], r["step"]) for r in rows] == [(f"case_{k}", "analyze")
                                                      for k in range(1, 5)]
    for row in rows:
        summary = json.loads((out / row["case"] / "analyze" / "summary.json").read_text())
        assert float(row["jrf_peak_n"]) == pytest.approx(summary["jrf_peak_n"], rel=1e-9)
        assert int(row["solved_frames"]) == summary["solved_frames"] == SAMPLES
        assert float(row["hand_load_kg"]) == float(row["load_kg"])
        assert float(row["body_weight_n"]) == pytest.approx(9.81 * float(row["weight_kg"]),
                                                            rel=1e-3)
        assert 60 <= float(row["weight_kg"]) <= 90
    # the same two subjects without and with 2 kg in the hand: the load raises the peak JRF
    assert [r["weight_kg"] for r in rows[:2]] == [r["weight_kg"] for r in rows[2:]]
    for unloaded, loaded in zip(rows[:2], rows[2:]):
        assert float(loaded["jrf_peak_n"]) > float(unloaded["jrf_peak_n"]) + 100
    assert (out / "population.png").stat().st_size > 10_000
    try:
        import pyarrow.parquet as pq
    except ImportError:  # summary.parquet is written where pyarrow is installed
        assert not (out / "summary.parquet").exists()
    else:
        table = pq.read_table(out / "summary.parquet").to_pylist()
        assert [r["jrf_peak_n"] for r in table] == pytest.approx(
            [float(r["jrf_peak_n"]) for r in rows], rel=1e-9)
    return rows


@pytest.fixture(scope="module")
def local_run(tmp_path_factory, motion):
    """The plan on 2 workers, stopped by Ctrl-C once the first case finished, then resumed."""
    folder = tmp_path_factory.mktemp("batch")
    plan, out = population_plan(folder, motion), folder / "out"
    command = [sys.executable, "-m", "shoulder_mj.cli.main", "batch", str(plan), "--out",
               str(out),
               "--jobs", "2"]
    first = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, start_new_session=True)
    deadline = time.monotonic() + 600
    while not list(out.glob(f"*/{RECORD_FILE}")):
        assert first.poll() is None and time.monotonic() < deadline, first.communicate()
        time.sleep(0.2)
    os.killpg(first.pid, signal.SIGINT)  # as Ctrl-C in a terminal: the batch and its workers
    stdout, stderr = first.communicate(timeout=300)
    finished = sorted(p.parent.name for p in out.glob(f"*/{RECORD_FILE}"))
    records = {name: (out / name / RECORD_FILE).read_bytes() for name in finished}
    second = batch(str(plan), "--out", str(out), "--jobs", "2")
    return first.returncode, stdout + stderr, finished, records, second, out


def test_interrupted_batch_keeps_finished_cases(local_run):
    code, stdout, finished, _, _, out = local_run
    assert code == 130, stdout
    assert "interrupted: the finished cases are kept" in stdout, stdout
    assert 1 <= len(finished) < 4
    assert f"{len(finished)} done" in stdout  # a case is done once its record is written
    for case in out.iterdir():  # an interrupted command leaves no staged files behind
        if case.is_dir() and case.name not in finished:
            assert not list(case.rglob(".shoulder_mj_staging-*"))


@pytest.mark.skipif(not os.path.exists("/proc/self/stat"), reason="reads a zombie's state "
                    "from Linux's /proc")
def test_interrupting_a_worker_that_just_exited_leaves_its_status_to_run_task():
    """Ctrl-C can reach a worker just as it exits on its own: the batch's SIGINT to it must not
    reap it (Popen.send_signal polls, and its poll took the exit status, so run_task's wait4
    found no child, ChildProcessError, and the interrupted batch ended with no summary: the
    failure of test_interrupted_batch_keeps_finished_cases seen under load)."""
    from shoulder_mj.workflows.runner import _interrupt

    process = subprocess.Popen([sys.executable, "-c", "pass"])
    deadline = time.monotonic() + 60
    while open(f"/proc/{process.pid}/stat").read().split(") ")[1][0] != "Z":
        assert time.monotonic() < deadline
        time.sleep(0.01)  # exited, not yet reaped (a zombie)
    _interrupt(process)
    pid, status, _ = os.wait4(process.pid, 0)  # still ours to reap
    assert pid == process.pid and os.waitstatus_to_exitcode(status) == 0


def test_a_worker_stopped_in_its_start_up_is_interrupted_not_an_error(tmp_path, monkeypatch):
    """Ctrl-C can reach a worker while Python itself starts (site's imports): it exits with code
    1 before it runs any of ours and writes no result. run_task read the task it had been given
    as the result (TypeError: cannot unpack a Task) and the interrupted batch ended 130 with no
    summary (test_interrupted_batch_keeps_finished_cases, under load); 2 of 60 workers sent
    SIGINT within 1.5 s of their start ended so. A sitecustomize raising KeyboardInterrupt is
    that Ctrl-C."""
    from shoulder_mj.workflows.runner import NO_RESULT, Task, _stopped, run_task

    (tmp_path / "sitecustomize.py").write_text("raise KeyboardInterrupt\n")
    monkeypatch.setenv("PYTHONPATH", f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    outcome = run_task(Task("case", "shoulder_mj.cli.main:run_commands", ([], {})))
    assert outcome.status == "failed" and outcome.error == f"{NO_RESULT} (exit code 1)"
    assert _stopped(outcome).status == "interrupted"  # while the batch stops
    assert _stopped(replace(outcome, error="analyze: a real error")).status == "failed"


def test_resumed_batch_skips_finished_cases_and_fills_the_summary(local_run):
    _, _, finished, records, second, out = local_run
    assert second.returncode == 0, second.stdout + second.stderr
    rows = check_population_summary(out)
    status = {r["case"]: r["status"] for r in rows}
    assert {c for c, s in status.items() if s == "skipped"} == set(finished)
    assert {c for c, s in status.items() if s == "done"} == set(status) - set(finished)
    for name, record in records.items():  # finished cases were left alone
        assert (out / name / RECORD_FILE).read_bytes() == record
    for row in rows:
        if row["status"] == "done":
            assert 50 < float(row["case_peak_rss_mb"]) < 2000
    # a third run finds everything finished
    third = batch(str(out.parent / "plan.toml"), "--out", str(out))
    assert third.returncode == 0 and "4 skipped" in third.stdout


def test_same_plan_on_a_dask_local_cluster(local_run, motion, tmp_path):
    pytest.importorskip("distributed", reason="the [cluster] extra (dask distributed) is not "
                        "installed")
    out = tmp_path / "out"
    result = batch(str(population_plan(tmp_path, motion)), "--out", str(out), "--dask", "local",
                   "--jobs", "2")
    assert result.returncode == 0, result.stdout + result.stderr
    rows = check_population_summary(out)
    assert all(r["status"] == "done" for r in rows)
    local = read_summary(local_run[-1])
    assert [float(r["jrf_peak_n"]) for r in rows] == pytest.approx(
        [float(r["jrf_peak_n"]) for r in local], rel=1e-9)


def test_failed_case_is_listed_and_the_others_go_on(motion, tmp_path):
    broken = tmp_path / "broken.mot"
    broken.write_text("not a motion\n", encoding="utf-8")
    plan = tmp_path / "plan.toml"
    plan.write_text(f"""strings = 1
[steps.analyze]
no_plots = true
[[trial]]
name = "good"
motion = "{motion}"
[[trial]]
name = "bad"
motion = "{broken}"
load_kg = 1.5
""", encoding="utf-8")
    result = batch(str(plan), "--out", str(tmp_path / "out"))
    assert result.returncode == 1, result.stdout + result.stderr
    failed = [line for line in result.stdout.splitlines() if line.startswith("failed:")]
    assert len(failed) == 1 and failed[0].startswith(f"failed: bad: analyze: {broken}")
    rows = {r["case"]: r for r in read_summary(tmp_path / "out")}
    assert rows["good"]["status"] == "done" and int(rows["good"]["solved_frames"]) == SAMPLES
    assert rows["bad"]["status"] == "failed" and rows["bad"]["error"] in failed[0]
    assert rows["bad"]["load_kg"] == "1.5"


BAD_PLANS = [
    ("unknown key", '[steps.analyze]\nno_plots = true\n[[trial]]\nmotion = "{m}"\nlod_kg = 2\n',
     5, "unknown key 'lod_kg'"),
    ("missing file", '[steps.analyze]\n[[trial]]\nmotion = "{m}"\n[[trial]]\n'
     'motion = "nowhere.mot"\n', 5, "no such file"),
    ("unknown option", '[steps.analyze]\nno_plots = true\nmethd = "sls"\n[[trial]]\n'
     'motion = "{m}"\n', 3, "methd"),
    ("option out of range", '[steps.analyze]\nload_kg = 1\n[[trial]]\nmotion = "{m}"\n', 2,
     "set by the batch"),
    ("parameter out of range", 'motion = "{m}"\n[population]\nn = 3\n[population.parameters]\n'
     'weight_kg = {{ distribution = "uniform", low = 10, high = 12 }}\n[steps.analyze]\n', 5,
     "weight_kg"),
    ("distribution without its parameters", 'motion = "{m}"\n[population]\nn = 3\n'
     '[population.parameters]\nheight_m = {{ distribution = "normal", mean = 1.7 }}\n'
     '[steps.analyze]\n', 5, "needs sd"),
    ("grid value out of range", 'motion = "{m}"\n[population]\n[population.parameters]\n'
     'gender = {{ values = ["male", "robot"] }}\n[steps.analyze]\n', 4, "robot"),
]


@pytest.mark.parametrize("text, line, words", [p[1:] for p in BAD_PLANS],
                         ids=[p[0] for p in BAD_PLANS])
def test_bad_plan_is_one_line_naming_its_line_before_any_case(text, line, words, motion,
                                                              tmp_path, capsys):
    plan = tmp_path / "plan.toml"
    plan.write_text(text.format(m=motion), encoding="utf-8")
    with pytest.raises(PlanError, match=rf"plan\.toml:{line}: .*{words}"):
        read_plan(plan, tmp_path / "out")
    assert main(["batch", str(plan), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and f"plan.toml:{line}:" in error
    assert not (tmp_path / "out").exists()


def _children(pid: int) -> list[int]:
    return [int(c) for task in Path(f"/proc/{pid}/task").iterdir()
            for c in (task / "children").read_text().split()]


def _command_line(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_text(errors="replace")
    except OSError:  # ended meanwhile
        return ""


def two_trial_plan(folder: Path, motion: Path) -> Path:
    plan = folder / "plan.toml"
    plan.write_text(f"""strings = 1
[steps.analyze]
no_plots = true
[[trial]]
name = "first"
motion = "{motion}"
[[trial]]
name = "second"
motion = "{motion}"
""", encoding="utf-8")
    return plan


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs /proc to find workers")
def test_lost_worker_fails_its_case_only_and_the_rerun_redoes_it(motion, tmp_path):
    plan, out = two_trial_plan(tmp_path, motion), tmp_path / "out"
    batch_process = subprocess.Popen([sys.executable, "-m", "shoulder_mj.cli.main", "batch",
                                      str(plan), "--out", str(out), "--jobs", "1"],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while True:  # the first case's worker process
        workers = [c for c in _children(batch_process.pid) if WORKER in _command_line(c)]
        if workers:
            break
        assert batch_process.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    os.kill(workers[0], signal.SIGKILL)
    stdout, stderr = batch_process.communicate(timeout=300)
    assert batch_process.returncode == 1, stdout + stderr
    assert "failed: first: worker process ended by SIGKILL" in stdout
    rows = {r["case"]: r["status"] for r in read_summary(out)}
    assert rows == {"first": "failed", "second": "done"}
    again = batch(str(plan), "--out", str(out))
    assert again.returncode == 0, again.stdout + again.stderr
    assert {r["case"]: r["status"] for r in read_summary(out)} == {"first": "done",
                                                                   "second": "skipped"}


def test_a_failed_step_marks_the_steps_after_it_not_run():
    case = Case("c", (("ik", (), Path("ik/c.mot")), ("analyze", (), Path("analyze"))), ())
    task = Task("c", "module:function")
    assert step_statuses(case, Outcome(task, "failed", "ik: no markers")) == [
        ("failed", "ik: no markers"), ("not run", "")]
    assert step_statuses(case, Outcome(task, "failed", "analyze: 3 frames failed")) == [
        ("done", ""), ("failed", "analyze: 3 frames failed")]
    lost = Outcome(task, "failed", "worker process ended by SIGKILL")  # no step to blame
    assert step_statuses(case, lost) == [("failed", lost.error)] * 2


def test_unreachable_dask_scheduler_is_one_line_and_writes_nothing(motion, tmp_path):
    pytest.importorskip("distributed", reason="the [cluster] extra (dask distributed) is not "
                        "installed")
    out = tmp_path / "out"
    result = subprocess.run([sys.executable, "-m", "shoulder_mj.cli.main", "batch",
                             str(population_plan(tmp_path, motion)), "--out", str(out),
                             "--dask", "tcp://127.0.0.1:9"], capture_output=True, text=True,
                            env={**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "2s"})
    assert result.returncode == 2, result.stdout + result.stderr
    assert "cannot reach the scheduler" in result.stderr.splitlines()[-1]
    assert not out.exists()


def test_trial_scaled_from_its_markers_runs_analyze_on_the_subject_ik_fitted(tmp_path):
    """subject = "markers": ik --scale auto writes the fitted subject beside its motion, and
    analyze takes that subject (on the generic model the fitted motion leaves the thorax, and
    analyze refuses it); the real excerpt of docs/real_subject.md."""
    data = Path(__file__).with_name("data") / "seth2019_excerpt"
    mapping = Path(__file__).parents[1] / "examples" / "marker_sets" / "seth2019.toml"
    plan = tmp_path / "plan.toml"
    plan.write_text(f"""strings = 1
[steps.ik]
[steps.analyze]
no_plots = true
[[trial]]
markers = "{data / 'ABD02_excerpt.trc'}"
mapping = "{mapping}"
subject = "markers"
""", encoding="utf-8")
    out = tmp_path / "out"
    (case,) = read_plan(plan, out).cases
    (_, ik, motion), (_, analyze, _) = case.commands
    fitted = motion.with_name(f"{motion.stem}_subject.toml")
    assert "--scale" in ik and analyze[analyze.index("--subject") + 1] == str(fitted)
    run = batch(str(plan), "--out", str(out), "--jobs", "1")
    assert run.returncode == 0, run.stdout + run.stderr
    assert fitted.is_file()
    rows = read_summary(out)
    assert [(r["step"], r["status"]) for r in rows] == [("ik", "done"), ("analyze", "done")]
    assert int(rows[1]["solved_frames"]) == int(rows[0]["frames"]) == 100
