"""GH joint reaction (SPEC §2): the muscle forces acting on the arm from MuJoCo's string paths,
the glenoid frame, the polyhedral stability cone and the stability ratio (Eq 6.7).

The joint reaction force (JRF) is the force the scapula exerts on the humerus at GH. Newton–Euler
of the arm (humerus, ulna, radius) gives JRF = F_arm - Σ_k f_k u_k, F_arm the net force the arm
needs (`InverseDynamicsResult.arm_force`) and u_k the net force of string k per unit tension on
the arm: affine in the string tensions f (SPEC §2).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from shoulder_mj.errors import InvalidParameterError, ModelDataError
from shoulder_mj.dynamics.inverse_dynamics import ARM_BODIES
from shoulder_mj.model.definition import Glenoid, ShoulderModel


@dataclass(frozen=True)
class StringWrenches:
    """Net force [N] and moment [N m] (about the thorax origin) of each string on the arm per
    newton of tension, thorax frame, shape (n_strings, 3)."""

    force: np.ndarray
    moment: np.ndarray

    def moment_about(self, point: np.ndarray) -> np.ndarray:
        """Moments about `point` [m] per newton of tension (n_strings, 3)."""
        return self.moment - np.cross(point, self.force)


class ArmStringForces:
    """Per-string forces on the arm from the path points MuJoCo computed last (`mj_tendon`).

    A string of tension f pulls each path point toward its neighbours; segments with both ends
    on the arm cancel, so the net wrench on the arm is f Σ u_ab at p_a over the segments from a
    point p_a on the arm to a point p_b off it (u_ab the unit vector p_a→p_b). Tangent points on
    a wrapping geom belong to the geom's body; the arc between them carries no net force.
    """

    def __init__(self, mj_model: mujoco.MjModel):
        if np.any(mj_model.wrap_type == mujoco.mjtWrap.mjWRAP_PULLEY):
            raise ModelDataError("string paths with pulleys are not supported (the exporter "
                                 "writes none)")
        self.mj_model = mj_model
        arm = {mj_model.body(b).id for b in ARM_BODIES}
        self._geom_on_arm = np.array([b in arm for b in mj_model.geom_bodyid])
        sites = mj_model.wrap_type == mujoco.mjtWrap.mjWRAP_SITE
        # sites in path order over all tendons: MuJoCo writes one path point per site
        self._site_on_arm = np.array([mj_model.site_bodyid[s] in arm
                                      for s in mj_model.wrap_objid[sites]])
        # the muscle strings in actuator order (the scapulothoracic equality tendons carry none)
        self._strings = mj_model.actuator_trnid[:, 0].copy()

    def __call__(self, mj_data: mujoco.MjData) -> StringWrenches:
        """The wrenches at the posture of mj_data's last `mj_tendon`."""
        m = self.mj_model
        count = int(mj_data.ten_wrapadr[-1] + mj_data.ten_wrapnum[-1])
        points = mj_data.wrap_xpos.reshape(-1, 3)[:count]
        objects = mj_data.wrap_obj.ravel()[:count]
        on_arm = np.empty(count, dtype=bool)
        is_site = objects == -1
        on_arm[is_site] = self._site_on_arm
        on_arm[~is_site] = self._geom_on_arm[objects[~is_site]]
        tendon = np.repeat(np.arange(m.ntendon), mj_data.ten_wrapnum)
        a = np.flatnonzero((tendon[:-1] == tendon[1:]) & (on_arm[:-1] != on_arm[1:]))
        b = a + 1
        inner = np.where(on_arm[a], a, b)  # the end on the arm
        outer = np.where(on_arm[a], b, a)
        pull = points[outer] - points[inner]
        pull /= np.linalg.norm(pull, axis=1, keepdims=True)
        force = np.zeros((m.ntendon, 3))
        moment = np.zeros((m.ntendon, 3))
        np.add.at(force, tendon[inner], pull)
        np.add.at(moment, tendon[inner], np.cross(points[inner], pull))
        return StringWrenches(force[self._strings], moment[self._strings])


def glenoid_axes(model: ShoulderModel, scapula_rotation: np.ndarray) -> np.ndarray:
    """Glenoid frame axes (columns: inferior→superior, posterior→anterior, lateral→medial) in
    the thorax frame for scapula rotations (..., 3, 3): `Glenoid.axes` carried by the scapula."""
    local = model.frames["scapula"].rotation.T @ model.glenoid.axes
    return scapula_rotation @ local


@dataclass(frozen=True)
class StabilityCone:
    """Polyhedral GH stability cone (SPEC §2, ψ ≤ 0), in glenoid-frame coordinates about GC.

    Apex GH; edges through `facets` points of the fossa ellipse (radii a_IS, a_PA in the glenoid
    plane through GC), evenly spaced in the ellipse's parametric angle: an inscribed polygon, so a
    force inside the polyhedral cone meets the glenoid plane inside the ellipse. normals (facets,
    3) point into the cone: the force the humerus exerts on the glenoid, c = -JRF, must satisfy
    normals · c ≥ 0 (glenoid-frame components).
    """

    apex: np.ndarray  # GH - GC in glenoid-frame coordinates [m]
    normals: np.ndarray

    @classmethod
    def of(cls, model: ShoulderModel, facets: int = 16) -> StabilityCone:
        if facets < 3:
            raise InvalidParameterError(f"a stability cone needs at least 3 facets, got {facets}")
        gl: Glenoid = model.glenoid
        apex = gl.axes.T @ (model.landmarks["GH"] - gl.center)
        if apex[2] >= 0.0:
            raise ModelDataError("GH lies medial to the glenoid plane (glenoid frame z ≥ 0): "
                                 "check GC and the glenoid landmarks")
        angle = 2.0 * np.pi * np.arange(facets) / facets
        rim = np.column_stack([gl.radius_inferior_superior * np.cos(angle),
                               gl.radius_posterior_anterior * np.sin(angle), np.zeros(facets)])
        edges = rim - apex
        normals = np.cross(edges, np.roll(edges, -1, axis=0))
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        normals *= np.sign(normals @ -apex)[:, None]  # the cone's axis GH→GC is inside
        return cls(apex, normals)


@dataclass(frozen=True)
class GlenoidIntersection:
    """Where the JRF line through GH meets the glenoid plane (SPEC §2, Eq 6.7), per frame.

    foci (n, 2) [m]: inferior→superior and posterior→anterior coordinates d_IS, d_PA from GC;
    stability_ratio SR = 1 - (d_IS/a_IS)² - (d_PA/a_PA)²: 1 centred, 0 on the rim, < 0 outside.
    Both are NaN where the humerus does not press on the glenoid (the force c = -JRF points
    away from the glenoid plane).
    """

    foci: np.ndarray
    stability_ratio: np.ndarray


def glenoid_intersection(model: ShoulderModel, jrf_glenoid: np.ndarray) -> GlenoidIntersection:
    """Eq 6.7 from JRF components in the glenoid frame (n, 3) [N]."""
    gl = model.glenoid
    apex = gl.axes.T @ (model.landmarks["GH"] - gl.center)
    compression = -np.asarray(jrf_glenoid, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = -apex[2] / compression[:, 2]  # GH + reach · c lies on the plane z = 0
        foci = apex[:2] + reach[:, None] * compression[:, :2]
    foci[~(compression[:, 2] > 0.0)] = np.nan
    ratio = 1.0 - (foci[:, 0] / gl.radius_inferior_superior) ** 2 \
        - (foci[:, 1] / gl.radius_posterior_anterior) ** 2
    return GlenoidIntersection(foci, ratio)
