"""Shared fixtures: the generic model, exported once per session into a temporary folder."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from shoulder_mj.export import MJCF_FILE, MJCF_GH6_FILE, URDF_FILE, export_model
from shoulder_mj.dynamics.loadsharing import FrameQP
from shoulder_mj.model.definition import load_model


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


def duality_gap(p: FrameQP, x: np.ndarray, tolerance: float = 1e-9) -> tuple[float, float]:
    """(primal cost, primal cost - Lagrange dual value) of x for the convex QP p, a certificate
    that needs no second solver: multipliers recovered from x alone (its constraints active to
    `tolerance`), clipped to their feasible signs, give a dual value that bounds every feasible
    cost from below (weak duality), so a zero gap makes x the global optimum."""
    active = p.active_set(x, tolerance)
    rows = np.vstack([p.equality, p.cone[active.on_facet]])
    free = ~active.on_bound
    nu = np.linalg.lstsq(rows[:, free].T, -(p.hessian * x)[free], rcond=None)[0]
    eq_dual = nu[:len(p.torques)]
    cone_dual = np.zeros(len(p.cone_upper))
    cone_dual[active.on_facet] = np.maximum(nu[len(p.torques):], 0.0)
    bound_force = p.hessian * x + rows.T @ nu  # = lower_dual - upper_dual (stationarity)
    lower_dual = np.where(active.on_lower, np.maximum(bound_force, 0.0), 0.0)
    upper_dual = np.where(active.on_upper & ~active.on_lower, np.maximum(-bound_force, 0.0), 0.0)
    residual = p.equality.T @ eq_dual + p.cone.T @ cone_dual - lower_dual + upper_dual
    finite_lower = np.where(lower_dual > 0, p.lower, 0.0)
    finite_upper = np.where(upper_dual > 0, p.upper, 0.0)
    dual = (-0.5 * np.sum(residual**2 / p.hessian) - eq_dual @ p.torques
            - cone_dual @ p.cone_upper + lower_dual @ finite_lower - upper_dual @ finite_upper)
    primal = 0.5 * float(np.sum(p.hessian * x**2))
    return primal, primal - float(dual)
