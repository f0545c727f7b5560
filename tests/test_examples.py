"""The example scripts run as a user would run them (STYLE.md §8), on their own small settings:
one per thesis scenario, on the top-level API only."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import shoulder_mj

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SMALL = {  # script: (arguments, a file it writes)
    "scale_subject.py": ((), "scaled_vs_generic.png"),
    "parameter_study.py": (("--values", "60", "100", "--samples", "11", "--strings", "1"),
                           "study_weight.csv"),
    "gh_estimation.py": (("--samples", "41"), "flexion_completed.trc"),
    "ik_from_markers.py": (("--samples", "41", "--cutoff", "6"), "abduction_ik.mot"),
    "initialisation.py": (("--periods", "2", "--span", "0.2"), "initialisation.png"),
    # 1 s: flexion 0-150° with 2 kg in 0.5 s needs more than the strings' strength at their
    # length at t = 0.1 s with one string per group (issue 25); 1 s solves every frame
    "sls_vs_eals.py": (("--duration", "1.0", "--samples", "6", "--strings", "1", "--no-plots"),
                       "eals/summary.json"),
    "head_translation.py": (("--window", "2.0", "2.03", "--elements", "500", "--strings", "1"),
                            "hht.sto"),
}


def test_every_example_is_run_here():
    assert set(SMALL) == {p.name for p in EXAMPLES.glob("*.py")}


@pytest.mark.parametrize("script", sorted(SMALL))
def test_example_uses_the_top_level_only(script):
    """Imports of shoulder_mj are `import shoulder_mj as smj`, names are in __all__."""
    tree = ast.parse((EXAMPLES / script).read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            assert not (node.module or "").startswith("shoulder_mj"), script
        elif isinstance(node, ast.Import):
            assert all(a.name == "shoulder_mj" or not a.name.startswith("shoulder_mj")
                       for a in node.names), script
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                and node.value.id == "smj":
            assert node.attr in shoulder_mj.__all__, f"{script}: smj.{node.attr}"


@pytest.mark.parametrize("script", sorted(SMALL))
def test_example_runs(tmp_path, script):
    arguments, produces = SMALL[script]
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *arguments, "--out",
                           str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / produces).is_file()
