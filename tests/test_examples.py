"""The example scripts run as a user would run them (STYLE.md §8), on their own small settings."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize(("script", "produces"), [
    ("scale_subject.py", "scaled_vs_generic.png"),
    ("ik_from_markers.py", "abduction_ik.mot"),
])
def test_example_runs(tmp_path, script, produces):
    done = subprocess.run([sys.executable, str(EXAMPLES / script), "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / produces).is_file()
