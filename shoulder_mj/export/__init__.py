"""Exporters: the model objects -> URDF, MJCF and OpenSim files (DESIGN.md "Files").

The URDF and MJCF writers are the model's own (``shoulder_mj.model.files``: Pinocchio and MuJoCo
are built from them); this stage adds the OpenSim model, whose wrap sides are decided along the
standard motions, and the cross-check against OpenSim. May import every stage up to ``forward``.
"""

from __future__ import annotations

from pathlib import Path

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.export.osim import OSIM_FILE, osim_string
from shoulder_mj.kinematics.scaling import Scaling, model_of
from shoulder_mj.model.definition import ShoulderModel
from shoulder_mj.model.files import (MESH_DIR, MESH_FILES, MJCF_FILE, MJCF_GH6_FILE,
                                     MJCF_MUSCLES_FILE, MODEL_FORMATS, SCENE_FILE, URDF_FILE,
                                     has_generic_geometry, model_texts, write_texts)

__all__ = ["DEFAULT_FORMATS", "FORMATS", "MESH_DIR", "MESH_FILES", "MJCF_FILE", "MJCF_GH6_FILE",
           "MJCF_MUSCLES_FILE", "OSIM_FILE", "SCENE_FILE", "URDF_FILE", "export_model",
           "has_generic_geometry"]

FORMATS = (*MODEL_FORMATS, "osim")
DEFAULT_FORMATS = MODEL_FORMATS


def export_model(model: ShoulderModel | Scaling, out_dir: str | Path,
                 strings: dict[str, int] | int | None = None,
                 formats: tuple[str, ...] = DEFAULT_FORMATS,
                 mesh_dir: str | None = MESH_DIR) -> dict[str, Path]:
    """Write a model (or a `Scaling`'s model) in `formats` into `out_dir`, strings per muscle
    group (None: the data file's), and return the paths by file name: "urdf" the URDF, "mjcf"
    the 3-DOF, the 6-DOF GH and the MuJoCo-muscle MJCF and scene.xml, "osim" the OpenSim model
    (docs/opensim.md). Bone meshes are
    referenced at `mesh_dir` (relative to the files; copied there when it lies inside
    `out_dir`) for the generic geometry only; None: no meshes. Every text is made before the
    first file is written."""
    model = model_of(model)
    unknown = [f for f in formats if f not in FORMATS]
    if unknown or not formats:
        raise InvalidParameterError(f"unknown export format(s) {', '.join(unknown) or '(none)'}; "
                                    f"known: {', '.join(FORMATS)}")
    texts = model_texts(model, strings, tuple(f for f in formats if f != "osim"), mesh_dir)
    if "osim" in formats:
        texts[OSIM_FILE] = osim_string(model, model.string_counts(strings))
    return write_texts(texts, out_dir, model, mesh_dir)
