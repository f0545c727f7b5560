"""Start-up (issue 23): `shoulder-mj --help`, `shoulder-mj <command> --help` and
`import shoulder_mj` import no numerical library, each checked in a fresh interpreter through
its sys.modules. Times: benchmarks/startup.py."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest

from shoulder_mj.cli.main import build_parser

NUMERICAL = ("numpy", "scipy", "pinocchio", "mujoco")
"""Libraries a help text or the bare import must not load (numba, ProxSuite and meshcat need
numpy, so they are covered)."""


def commands(parser: argparse.ArgumentParser, prefix: tuple[str, ...] = ()
             ) -> list[tuple[str, ...]]:
    """Every command path of the parser: ("export",), ("emg", "process"), ..."""
    found = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found.append((*prefix, name))
                found += commands(sub, (*prefix, name))
    return found


COMMANDS = commands(build_parser())


def loaded_after(code: str) -> tuple[list[str], str]:
    """The NUMERICAL libraries in sys.modules after running `code` in a fresh interpreter, and
    what it printed."""
    probe = (f"{code}\nimport json, sys\nprint('LOADED', json.dumps(sorted("
             f"{{m.split('.')[0] for m in sys.modules}} & {set(NUMERICAL)!r})))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    output, _, loaded = done.stdout.rpartition("LOADED ")
    return json.loads(loaded), output


def test_the_parser_knows_every_command():
    assert {c[0] for c in COMMANDS} >= {"export", "view", "moment-arms", "demo", "emg", "motion",
                                        "ik", "scale", "analyze", "study", "simulate"}
    assert ("emg", "process") in COMMANDS and ("emg", "synthetic") in COMMANDS


@pytest.mark.parametrize("command", [(), *COMMANDS], ids=lambda c: " ".join(c) or "top")
def test_help_imports_no_numerical_library(command):
    loaded, output = loaded_after(
        "from shoulder_mj.cli.main import main\n"
        f"assert main({[*command, '--help']!r}) == 0")
    assert loaded == [], f"shoulder-mj {' '.join(command)} --help imported {loaded}"
    assert output.startswith(f"usage: shoulder-mj {' '.join(command)}".rstrip())


def test_import_shoulder_mj_is_light():
    loaded, _ = loaded_after("import shoulder_mj\nassert 'analyze' in shoulder_mj.__all__")
    assert loaded == []


def test_a_command_still_loads_what_it_needs():
    """The probe can fail: a name of the API loads its numerical libraries on first use."""
    loaded, _ = loaded_after("import shoulder_mj\nshoulder_mj.load_model")
    assert "numpy" in loaded
