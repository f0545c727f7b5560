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


def rest_constraint_levels(mjcf_path) -> list[float]:
    """Φ_TS, Φ_AI of an exported MJCF at its keyframe `rest`, from its sites and ellipsoid geoms
    (independent of the model objects)."""
    import numpy as np

    m = mujoco.MjModel.from_xml_path(str(mjcf_path))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("rest").id)
    mujoco.mj_forward(m, d)
    levels = []
    for label in ("TS", "AI"):
        geom = m.geom(f"thorax_ellipsoid_{label}")
        p = d.site_xpos[m.site(f"landmark_{label}").id]
        levels.append(float(np.sum(((p - d.geom_xpos[geom.id]) / m.geom_size[geom.id]) ** 2) - 1))
    return levels
