"""The model's own files: URDF (Pinocchio, other tools) and MJCF (MuJoCo) written from the model
objects (``write_model_files``), and the shipped generic ones as package data (assets/ of the
repository, ``model_files``), for other tools, robot_descriptions-style. The OpenSim model is a
later stage's (``export``): it needs the kinematics (the standard motions decide its wrap
sides)."""

from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path

import numpy as np

from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.model.definition import BODIES, ShoulderModel, load_model
from shoulder_mj.model.mjcf import mjcf_string, scene_string
from shoulder_mj.model.urdf import urdf_string

URDF_FILE = "shoulder_elbow.urdf"
MJCF_FILE = "shoulder_elbow.xml"
MJCF_GH6_FILE = "shoulder_elbow_gh6.xml"
MJCF_MUSCLES_FILE = "shoulder_elbow_muscles.xml"
SCENE_FILE = "scene.xml"
MODEL_FORMATS = ("urdf", "mjcf")
"""The formats written here; ``export.FORMATS`` adds "osim"."""
MESH_DIR = "meshes"  # bone meshes, next to the exported files
MESH_FILES = tuple(f"{body}.stl" for body in BODIES) + ("LICENSE-APACHE-2.0", "NOTICE")

MODEL_FILES = {
    "urdf": "urdf/shoulder_elbow.urdf",
    "mjcf": "mjcf/shoulder_elbow.xml",
    "mjcf_gh6": "mjcf/shoulder_elbow_gh6.xml",
    "mjcf_muscles": "mjcf/shoulder_elbow_muscles.xml",
    "scene": "mjcf/scene.xml",
    "meshes": "meshes",
}


def model_files() -> dict[str, Path]:
    """{"urdf", "mjcf", "mjcf_gh6", "mjcf_muscles", "scene", "meshes"} -> path of the shipped
    file (meshes: the folder). Load them in any tool, e.g.
    `mujoco.MjModel.from_xml_path(str(model_files()["scene"]))`."""
    root = Path(str(resources.files("shoulder_mj") / "assets"))
    paths = {key: root / relative for key, relative in MODEL_FILES.items()}
    missing = [str(p) for p in paths.values() if not p.exists()]
    if missing:
        raise InputFileError("shipped model files missing (broken installation?): "
                             + ", ".join(missing))
    return paths


def has_generic_geometry(model: ShoulderModel) -> bool:
    """True when the model's landmarks are the generic model's (to 1e-9 m): the bone meshes,
    MoBL geometry in the generic thorax frame, fit it (a scaled subject's bones would not)."""
    generic = load_model().landmarks
    return generic.keys() == model.landmarks.keys() and all(
        np.allclose(model.landmarks[c], generic[c], rtol=0, atol=1e-9) for c in generic)


def model_texts(model: ShoulderModel, strings: dict[str, int] | int | None = None,
                formats: tuple[str, ...] = MODEL_FORMATS, mesh_dir: str | None = MESH_DIR
                ) -> dict[str, str]:
    """File name -> text of the model's files in ``formats`` ("urdf": the URDF; "mjcf": the
    3-DOF, 6-DOF GH and MuJoCo-muscle MJCF and scene.xml), strings per muscle group (None: the
    data file's); bone meshes referenced at ``mesh_dir`` for the generic geometry only."""
    unknown = [f for f in formats if f not in MODEL_FORMATS]
    if unknown:
        raise InvalidParameterError(f"unknown model file format(s) {', '.join(unknown)}; "
                                    f"known: {', '.join(MODEL_FORMATS)}")
    counts = model.string_counts(strings)
    meshes = mesh_dir if mesh_dir is not None and has_generic_geometry(model) else None
    writers = {
        URDF_FILE: ("urdf", lambda: urdf_string(model, counts, meshes)),
        MJCF_FILE: ("mjcf", lambda: mjcf_string(model, counts, gh_translations=False,
                                                mesh_dir=meshes)),
        MJCF_GH6_FILE: ("mjcf", lambda: mjcf_string(model, counts, gh_translations=True,
                                                    mesh_dir=meshes)),
        MJCF_MUSCLES_FILE: ("mjcf", lambda: mjcf_string(model, counts, gh_translations=False,
                                                        actuators="muscle", mesh_dir=meshes)),
        SCENE_FILE: ("mjcf", lambda: scene_string(MJCF_FILE)),
    }
    return {name: write() for name, (fmt, write) in writers.items() if fmt in formats}


def write_texts(texts: dict[str, str], out_dir: str | Path, model: ShoulderModel,
                mesh_dir: str | None = MESH_DIR) -> dict[str, Path]:
    """Write file name -> text into ``out_dir`` (made if missing); copy the bone meshes to
    ``mesh_dir`` when it lies inside ``out_dir``, the model has the generic geometry and a URDF
    or MJCF is among the files. Returns the paths by file name."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for name, text in texts.items():
        paths[name] = out / name
        paths[name].write_text(text, encoding="utf-8")
    with_meshes = {URDF_FILE, MJCF_FILE} & texts.keys()
    if (mesh_dir is not None and ".." not in Path(mesh_dir).parts and with_meshes
            and has_generic_geometry(model)):
        (out / mesh_dir).mkdir(parents=True, exist_ok=True)
        for name in MESH_FILES:
            shutil.copyfile(model_files()["meshes"] / name, out / mesh_dir / name)
    return paths


def write_model_files(model: ShoulderModel, out_dir: str | Path,
                      strings: dict[str, int] | int | None = None,
                      formats: tuple[str, ...] = MODEL_FORMATS,
                      mesh_dir: str | None = MESH_DIR) -> dict[str, Path]:
    """Write the model's URDF and/or MJCF files (``model_texts``) into ``out_dir``; returns the
    paths by file name."""
    return write_texts(model_texts(model, strings, formats, mesh_dir), out_dir, model, mesh_dir)
