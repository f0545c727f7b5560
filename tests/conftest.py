"""Shared fixtures: the generic model, exported once per session into a temporary folder."""

from __future__ import annotations

import mujoco
import pytest

from shoulder_mj.export import MJCF_FILE, MJCF_GH6_FILE, URDF_FILE, export_model
from shoulder_mj.model import load_model


@pytest.fixture(scope="session")
def generic_model():
    return load_model()


@pytest.fixture(scope="session")
def exported(generic_model, tmp_path_factory):
    """Paths of the exported URDF, MJCF and gh6 MJCF (default string counts)."""
    paths = export_model(generic_model, tmp_path_factory.mktemp("export"))
    return {"urdf": paths[URDF_FILE], "mjcf": paths[MJCF_FILE], "gh6": paths[MJCF_GH6_FILE]}


@pytest.fixture(scope="session")
def mj_model(exported):
    return mujoco.MjModel.from_xml_path(str(exported["mjcf"]))
