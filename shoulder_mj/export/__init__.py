"""Exporters: the model objects -> URDF and MJCF files (DESIGN.md "Files")."""

from pathlib import Path

from ..model import ShoulderModel
from .mjcf import mjcf_string
from .urdf import urdf_string

URDF_FILE = "shoulder_elbow.urdf"
MJCF_FILE = "shoulder_elbow.xml"
MJCF_GH6_FILE = "shoulder_elbow_gh6.xml"


def export_model(model: ShoulderModel, out_dir: str | Path,
                 strings: dict[str, int] | int | None = None) -> dict[str, Path]:
    """Write the URDF, the 3-DOF MJCF and the 6-DOF GH MJCF into `out_dir`; return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    counts = model.string_counts(strings)
    files = {
        URDF_FILE: urdf_string(model, counts),
        MJCF_FILE: mjcf_string(model, counts, gh_translations=False),
        MJCF_GH6_FILE: mjcf_string(model, counts, gh_translations=True),
    }
    paths = {}
    for name, text in files.items():
        paths[name] = out / name
        paths[name].write_text(text, encoding="utf-8")
    return paths
