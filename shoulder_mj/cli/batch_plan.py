"""The plan of `shoulder-mj batch` (docs/batch.md): trials or a population, and the commands to run
on each, read and checked whole before any case starts; every error is one line naming the
plan's line.

    model = "my_model.toml"          # optional: --model of every command
    [steps.ik]                       # the steps in order; keys are the command's options
    smooth = 0
    [steps.analyze]
    method = "sls"
    [[trial]]                        # one case per trial
    markers = "ABD02.trc"            # paths relative to the plan
    mapping = "seth2019.toml"
    subject = "subject.toml"         # or "markers": ik --scale auto; later steps take its fit
    load_kg = 2.0

or, instead of trials, a population along one motion:

    motion = "scapular-abduction"
    [population]
    n = 100                          # samples per grid point
    seed = 1
    [population.parameters]
    height_m = { distribution = "normal", mean = 1.75, sd = 0.07 }
    gender = { values = ["male", "female"] }          # a grid: every value
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import itertools
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shoulder_mj.cli import (kinematics as cli_kinematics, loadsharing as cli_loadsharing,
                             simulate as cli_simulate)
from shoulder_mj.cli.common import OneLineParser
from shoulder_mj.errors import InputFileError, ShoulderModelError
from shoulder_mj.kinematics.rhythm import PRESETS
from shoulder_mj.model.definition import load_model
from shoulder_mj.model.subject import SUBJECT_KEYS, subject_from_table

STEPS = ("ik", "analyze", "simulate")
TRIAL_KEYS = ("name", "markers", "mapping", "emg", "subject", "load_kg", "motion")
PLAN_KEYS = ("model", "strings", "motion", "steps", "trial", "population")
POPULATION_KEYS = ("n", "seed", "parameters")
# the options batch sets itself, from the trial, the population or the plan
SET_BY_BATCH = ("out", "model", "subject", "strings", "mapping", "emg", "load_kg", "scale")
SCALE_FROM_MARKERS = "markers"
PARAMETERS = (*(k for k in SUBJECT_KEYS if k not in ("pcsa_cm2", "static_trial")), "load_kg")
DISTRIBUTIONS = {"normal": ("mean", "sd"), "uniform": ("low", "high"), "choice": ("values",)}
OPTIONAL = {"normal": ("low", "high")}  # a normal truncated to [low, high]


@dataclass(frozen=True)
class Case:
    """One case: its folder name, the command lines of its steps (in order, each with the
    step's output path), the input files they read, and the values that tell it apart
    (trial fields or sampled parameters) for the summary table."""

    name: str
    commands: tuple[tuple[str, tuple[str, ...], Path], ...]
    inputs: tuple[Path, ...]
    values: dict = field(default_factory=dict)
    subject: dict | None = None  # a population case's subject table, written to its folder


@dataclass(frozen=True)
class Plan:
    path: Path
    cases: tuple[Case, ...]
    parameters: tuple[str, ...] = ()  # a population's varied parameters (figure axes)


class PlanError(InputFileError):
    """A bad plan: one line naming the plan file and line."""


class _Lines:
    """The plan's text, to name the line of a key: `at(path, message)` is the PlanError."""

    HEADER = re.compile(r"^\s*(\[\[?)\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")
    KEY = re.compile(r"^\s*([A-Za-z0-9_.\"' -]+?)\s*=")

    def __init__(self, path: Path, text: str):
        self.path, self.lines = path, text.splitlines()

    def line(self, path: tuple) -> int:
        """The line (1-based) of the key at `path` (table names, array indices, keys), or of
        the nearest enclosing table or inline table that the text shows."""
        best, depth, section, counts = 1, -1, (), {}
        for number, text in enumerate(self.lines, 1):
            header = self.HEADER.match(text)
            if header:
                names = tuple(_parts(header.group(2)))
                if header.group(1) == "[[":
                    counts[names] = counts.get(names, -1) + 1
                    section = (*names, counts[names])
                else:
                    section = names
                    for k in range(len(names), 0, -1):  # [trial.x] after [[trial]]
                        if names[:k] in counts:
                            section = (*names[:k], counts[names[:k]], *names[k:])
                            break
                keys = section
            else:
                key = self.KEY.match(text)
                if not key:
                    continue
                keys = (*section, *_parts(key.group(1)))
            if path[:len(keys)] == keys and len(keys) > depth:
                best, depth = number, len(keys)
        return best

    def error(self, path: tuple, message: str) -> PlanError:
        return PlanError(f"{self.path}:{self.line(path)}: {message}")


def _parts(dotted: str) -> list[str]:
    return [p.strip().strip("\"'") for p in dotted.split(".")]


def read_plan(path: str | Path, out: Path) -> Plan:
    """Read and check the plan at `path` into its cases, their outputs under `out`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        table = tomllib.loads(text)
    except (OSError, UnicodeDecodeError) as exc:
        raise PlanError(f"{path}: cannot read the plan: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise PlanError(f"{path}: the plan is not valid TOML: {exc}") from None
    lines = _Lines(path, text)
    _known(lines, (), table, PLAN_KEYS)
    steps = table.get("steps")
    if not isinstance(steps, dict) or not steps:
        raise lines.error(("steps",), "give the steps to run: [steps.ik], [steps.analyze] "
                          "and/or [steps.simulate]")
    _known(lines, ("steps",), steps, STEPS, "step")
    if ("trial" in table) == ("population" in table):
        raise lines.error((), "give [[trial]] tables or a [population], one of them")
    common = _common_options(lines, table, path.parent)
    try:
        model = load_model(common[1][0] if common[1] else None)
    except ShoulderModelError as exc:
        raise lines.error(("model",), " ".join(str(exc).split())) from None
    if "trial" in table:
        cases = _trial_cases(lines, table, steps, common, path.parent, out, model)
        parameters: tuple[str, ...] = ()
    else:
        cases, parameters = _population_cases(lines, table, steps, common, path.parent, out,
                                              model)
    parser = _step_parser()
    for case in cases:
        for step, argv, _ in case.commands:
            _check_command(lines, parser, step, argv, steps[step])
    return Plan(path, tuple(cases), parameters)


def _known(lines: _Lines, where: tuple, table: dict, known: tuple, what: str = "key") -> None:
    for key in table:
        if key not in known:
            raise lines.error((*where, key), f"unknown {what} {key!r}; known: {', '.join(known)}")


def _file(lines: _Lines, where: tuple, value, folder: Path) -> Path:
    """An input file named in the plan (relative to the plan's folder) that must exist."""
    if not isinstance(value, str) or not value:
        raise lines.error(where, f"{where[-1]} must be a file path, got {value!r}")
    resolved = (folder / value).resolve()
    if not resolved.is_file():
        raise lines.error(where, f"{where[-1]}: no such file {resolved}")
    return resolved


def _common_options(lines: _Lines, table: dict, folder: Path) -> tuple[list[str], list[Path]]:
    """--model and --strings of every command, and the model file as an input."""
    argv, inputs = [], []
    if "model" in table:
        model = _file(lines, ("model",), table["model"], folder)
        argv += ["--model", str(model)]
        inputs.append(model)
    if "strings" in table:
        argv += ["--strings", _text(table["strings"])]
    return argv, inputs


def _text(value) -> str:
    return ("true" if value else "false") if isinstance(value, bool) else str(value)


def _options(table: dict) -> list[str]:
    """A step table as command-line options: key = value -> --key value, true -> --key,
    false -> nothing, a list -> --key v1 v2."""
    argv: list[str] = []
    for key, value in table.items():
        option = "--" + key.replace("_", "-")
        if value is True:
            argv.append(option)
        elif isinstance(value, list):
            argv += [option, *map(_text, value)]
        elif value is not False:
            argv += [option, _text(value)]
    return argv


def _step_table(lines: _Lines, steps: dict, step: str, reserved: tuple[str, ...]) -> dict:
    options = steps[step]
    if not isinstance(options, dict):
        raise lines.error(("steps", step), f"step {step} must be a table of its options")
    for key in options:
        if key.replace("-", "_") in reserved:
            raise lines.error(("steps", step, key), f"step {step}: {key} is set by the batch "
                              "(from the trial, the population or the plan)")
    return options


def _step_parser() -> argparse.ArgumentParser:
    """A parser of the step commands only (ik, analyze, simulate), as `shoulder-mj` has them."""
    parser = OneLineParser(prog="shoulder-mj")
    subparsers = parser.add_subparsers(dest="command", required=True)
    for area in (cli_kinematics, cli_loadsharing, cli_simulate):
        area.register(subparsers)
    return parser


def _check_command(lines: _Lines, parser: argparse.ArgumentParser, step: str,
                   argv: tuple[str, ...], options: dict) -> None:
    """Parse the command line as `shoulder-mj` would; a usage error names the step's line."""
    message = io.StringIO()
    with contextlib.redirect_stderr(message):
        try:
            parser.parse_args(list(argv))
            return
        except SystemExit:
            pass
    text = " ".join(message.getvalue().split()).removeprefix("shoulder-mj: error: ")
    text = re.sub(r" \(see shoulder-mj --help\)$", "", text)
    key = next((k for k in options if f"--{k.replace('_', '-')}" in text), None)
    raise lines.error(("steps", step, *(() if key is None else (key,))), f"step {step}: {text}")


def _trial_cases(lines, table, steps, common, folder, out, model) -> list[Case]:
    trials = table["trial"]
    if not isinstance(trials, list) or not trials:
        raise lines.error(("trial",), "trial must be [[trial]] tables")
    cases, names = [], {}
    for k, trial in enumerate(trials):
        where = ("trial", k)
        _known(lines, where, trial, TRIAL_KEYS)
        if "ik" in steps and "markers" not in trial:
            raise lines.error(where, "the ik step needs the trial's markers")
        if "ik" not in steps and "analyze" in steps and "motion" not in trial:
            raise lines.error(where, "without an ik step, analyze needs the trial's motion")
        name = trial.get("name", Path(str(trial.get("markers", trial.get("motion", "")))).stem)
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
            raise lines.error((*where, "name"), f"trial name {name!r}: use letters, digits, "
                              "_ . -")
        if name in names:
            raise lines.error((*where, "name"), f"trial name {name!r} is the name of trial "
                              f"{names[name] + 1} too")
        names[name] = k
        files = {key: _file(lines, (*where, key), trial[key], folder)
                 for key in ("markers", "mapping", "emg", "motion") if key in trial}
        subject = trial.get("subject")
        if subject is not None and subject != SCALE_FROM_MARKERS:
            files["subject"] = _file(lines, (*where, "subject"), subject, folder)
            try:
                subject_from_table(tomllib.loads(files["subject"].read_text(encoding="utf-8")),
                                   files["subject"], model)
            except (ShoulderModelError, tomllib.TOMLDecodeError) as exc:
                raise lines.error((*where, "subject"), " ".join(str(exc).split())) from None
        if subject == SCALE_FROM_MARKERS and "ik" not in steps:
            raise lines.error((*where, "subject"), "subject = \"markers\" scales in the ik step; "
                              "add [steps.ik]")
        load = trial.get("load_kg", 0.0)
        if isinstance(load, bool) or not isinstance(load, (int, float)) or not load >= 0 \
                or not math.isfinite(load):
            raise lines.error((*where, "load_kg"), f"load_kg must be a mass >= 0 [kg], got "
                              f"{load!r}")
        if "emg" in files and steps.get("analyze", {}).get("method") != "eals":
            raise lines.error((*where, "emg"), "emg drives analyze's EALS: set method = "
                              "\"eals\" in [steps.analyze]")
        if steps.get("analyze", {}).get("method") == "eals" and "emg" not in files:
            raise lines.error((*where,), "analyze method eals needs the trial's emg")
        motion = str(files["motion"]) if "motion" in files else None
        cases.append(_case(lines, name, steps, common, out / name, files, motion,
                           subject == SCALE_FROM_MARKERS, float(load),
                           {"trial": name, "load_kg": float(load)}))
    return cases


def _case(lines, name: str, steps: dict, common, folder: Path, files: dict[str, Path],
          motion: str | None, scale: bool, load_kg: float, values: dict,
          subject_table: dict | None = None, population: bool = False) -> Case:
    """The command lines of one case's steps, each writing into folder/<step>. `motion`: what
    analyze (and, for a population, simulate) runs along; an ik step replaces it by its own
    output."""
    model_argv, inputs = common
    subject_argv = ["--subject", str(files["subject"])] if "subject" in files else []
    commands = []
    for step in steps:
        if step == "ik":
            options = _step_table(lines, steps, step, SET_BY_BATCH + ("markers",))
            target = folder / "ik" / f"{files['markers'].stem}.mot"
            argv = ["ik", str(files["markers"]), "--out", str(target),
                    *_without_strings(model_argv), *subject_argv]
            if "mapping" in files:
                argv += ["--mapping", str(files["mapping"])]
            if scale:  # ik writes the fitted subject beside its motion: the later steps' own
                argv += ["--scale", "auto"]
                subject_argv = ["--subject", str(target.with_name(f"{target.stem}_subject.toml"))]
            motion = str(target)
        else:
            sets_motion = motion is not None and (step == "analyze" or population)
            options = _step_table(lines, steps, step,
                                  SET_BY_BATCH + (("motion",) if sets_motion else ()))
            target = folder / step
            argv = [step, "--out", str(target), *model_argv, *subject_argv]
            if load_kg:
                argv += ["--load-kg", repr(load_kg)]
            if sets_motion:
                argv += ["--motion", motion]
            if step == "analyze" and "emg" in files:
                argv += ["--emg", str(files["emg"])]
        commands.append((step, tuple(argv + _options(options)), target))
    return Case(name, tuple(commands), (*inputs, *files.values()), values, subject_table)


def _without_strings(argv: list[str]) -> list[str]:
    """ik has no --strings (it moves the skeleton only)."""
    if "--strings" not in argv:
        return argv
    k = argv.index("--strings")
    return argv[:k] + argv[k + 2:]


def _population_cases(lines, table, steps, common, folder, out,
                      model) -> tuple[list[Case], tuple]:
    population = table["population"]
    if not isinstance(population, dict):
        raise lines.error(("population",), "population must be a table")
    _known(lines, ("population",), population, POPULATION_KEYS)
    if "ik" in steps:
        raise lines.error(("steps", "ik"), "a population has no markers: steps analyze and/or "
                          "simulate")
    parameters = population.get("parameters")
    if not isinstance(parameters, dict) or not parameters:
        raise lines.error(("population",), "give [population.parameters]: name = { distribution"
                          " = ..., ... } or { values = [...] }")
    _known(lines, ("population", "parameters"), parameters, PARAMETERS, "parameter")
    n = population.get("n", 1)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise lines.error(("population", "n"), f"n must be a whole number >= 1, got {n!r}")
    seed = population.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise lines.error(("population", "seed"), f"seed must be a whole number >= 0, got "
                          f"{seed!r}")
    grids, samples = {}, {}
    rng = np.random.default_rng(seed)
    for name, spec in parameters.items():
        where = ("population", "parameters", name)
        if not isinstance(spec, dict):
            raise lines.error(where, f"parameter {name}: give {{ distribution = ..., ... }} or "
                              "{ values = [...] }")
        if "distribution" in spec:
            samples[name] = _sample(lines, where, spec, n, rng)
        elif set(spec) == {"values"} and isinstance(spec["values"], list) and spec["values"]:
            grids[name] = spec["values"]
        else:
            raise lines.error(where, f"parameter {name}: a grid is {{ values = [...] }}, a "
                              f"distribution {{ distribution = one of {', '.join(DISTRIBUTIONS)}"
                              ", ... }")
    motion = table.get("motion", "scapular-abduction")
    files: dict[str, Path] = {}
    if not isinstance(motion, str):
        raise lines.error(("motion",), f"motion must be a preset name or a .mot file, got "
                          f"{motion!r}")
    if motion not in PRESETS:
        files["motion"] = _file(lines, ("motion",), motion, folder)
    if "simulate" in steps and "motion" in files:
        raise lines.error(("motion",), "simulate runs presets only: "
                          + ", ".join(PRESETS))
    grid_points = list(itertools.product(*grids.values())) or [()]
    total = len(grid_points) * n
    width = len(str(total))
    cases = []
    for g, point in enumerate(grid_points):
        for s in range(n):
            values = {**dict(zip(grids, point)), **{k: v[s] for k, v in samples.items()}}
            values = {k: values[k] for k in parameters}  # the plan's order
            subject = {k: v for k, v in values.items() if k != "load_kg"}
            try:
                subject_from_table(subject, "population", model)
            except ShoulderModelError as exc:
                key = next((k for k in subject if f"'{k}" in str(exc)), None)
                raise lines.error(("population", "parameters", *(() if key is None else (key,))),
                                  f"case {g * n + s + 1}: " + " ".join(str(exc).split())) \
                    from None
            name = f"case_{g * n + s + 1:0{width}d}"
            case_files = dict(files)
            if subject:
                case_files["subject"] = out / name / "subject.toml"
            cases.append(_case(lines, name, steps, common, out / name, case_files,
                               str(files.get("motion", motion)), False,
                               float(values.get("load_kg", 0.0)), values, subject or None,
                               population=True))
    return cases, tuple(parameters)


def _sample(lines: _Lines, where: tuple, spec: dict, n: int, rng) -> list:
    """n draws of a parameter's distribution (normal: optionally truncated to [low, high])."""
    kind = spec["distribution"]
    if kind not in DISTRIBUTIONS:
        raise lines.error((*where, "distribution"), f"unknown distribution {kind!r}; known: "
                          f"{', '.join(DISTRIBUTIONS)}")
    needed, optional = DISTRIBUTIONS[kind], OPTIONAL.get(kind, ())
    missing = [k for k in needed if k not in spec]
    if missing:
        raise lines.error(where, f"{where[-1]}: distribution {kind} needs "
                          + " and ".join(missing))
    _known(lines, where, spec, ("distribution", *needed, *optional))
    if kind == "choice":
        values = spec["values"]
        if not isinstance(values, list) or not values:
            raise lines.error((*where, "values"), "choice needs a non-empty list of values")
        return [values[i] for i in rng.integers(len(values), size=n)]
    numbers = {}
    for key in (*needed, *optional):
        if key in spec:
            value = spec[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise lines.error((*where, key), f"{where[-1]}: {key} must be a number, got "
                                  f"{value!r}")
            numbers[key] = float(value)
    if kind == "uniform":
        if not numbers["low"] < numbers["high"]:
            raise lines.error(where, f"{where[-1]}: uniform needs low < high")
        return rng.uniform(numbers["low"], numbers["high"], n).tolist()
    if not numbers["sd"] > 0:
        raise lines.error((*where, "sd"), f"{where[-1]}: sd must be > 0")
    low, high = numbers.get("low", -math.inf), numbers.get("high", math.inf)
    if not low < high or not low <= numbers["mean"] <= high:
        raise lines.error(where, f"{where[-1]}: need low < high with the mean between them")
    drawn = rng.normal(numbers["mean"], numbers["sd"], n)
    for _ in range(1000):  # truncation by redrawing the samples outside
        outside = (drawn < low) | (drawn > high)
        if not outside.any():
            return drawn.tolist()
        drawn[outside] = rng.normal(numbers["mean"], numbers["sd"], int(outside.sum()))
    raise lines.error(where, f"{where[-1]}: [low, high] holds almost none of the normal")


def digest(path: Path) -> str:
    """sha256 of a file's bytes."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def subject_text(table: dict) -> str:
    """A subject table as the TOML of a subject file."""
    return "".join(f"{k} = {v!r}\n" if not isinstance(v, str) else f'{k} = "{v}"\n'
                   for k, v in table.items())


