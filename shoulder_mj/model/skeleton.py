"""The rigid-body skeleton in Pinocchio: landmarks, scapulothoracic constraints and their
Jacobians (SPEC §1, Eq 2.10 / 4.2), in the coordinate order of DESIGN.md."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numba import njit

from shoulder_mj.model.mjcf import num
from shoulder_mj.model.urdf import body_inertial, body_placements, landmark_origin, urdf_string
from shoulder_mj.model.definition import BODIES, ShoulderModel
from shoulder_mj.names import COORDINATES


class Skeleton:
    """Pinocchio model built from the model's URDF; q is always in COORDINATES order [rad].
    ``like``: a skeleton of another scaling of the same model (the same coordinates, joint
    stops and landmark bodies), whose Pinocchio model is copied and given this model's numbers
    instead (``_replaced``: four times faster than writing and parsing the URDF)."""

    def __init__(self, model: ShoulderModel, like: Skeleton | None = None):
        self.model = model
        if like is not None and _same_tree(like.model, model):
            self.pin_model = _replaced(like.pin_model, model)
        else:
            self.pin_model = pin.buildModelFromXML(urdf_string(model, {}, tool_inertials=False,
                                                               extension=False))
        self.pin_data = self.pin_model.createData()
        self._index = np.array([self.pin_model.joints[self.pin_model.getJointId(n)].idx_q
                                for n in COORDINATES])
        self._frame = {code: self.pin_model.getFrameId(f"landmark_{code}")
                       for code in model.landmarks}
        self._ellipsoids = {"TS": model.ribcage_ts, "AI": model.ribcage_ai}

    def to_pinocchio(self, q: np.ndarray) -> np.ndarray:
        """Coordinates in DESIGN.md order -> Pinocchio's configuration vector."""
        out = np.zeros(self.pin_model.nq)
        out[self._index] = q
        return out

    def from_pinocchio(self, vector: np.ndarray) -> np.ndarray:
        return np.asarray(vector)[self._index]

    def landmark_positions(self, q: np.ndarray, codes=None) -> dict[str, np.ndarray]:
        """Landmarks in the thorax frame [m] at posture q."""
        pin.framesForwardKinematics(self.pin_model, self.pin_data, self.to_pinocchio(q))
        codes = self._frame if codes is None else codes
        return {c: self.pin_data.oMf[self._frame[c]].translation.copy() for c in codes}

    def marker_positions(self, q: np.ndarray, codes) -> dict[str, np.ndarray]:
        """The model's marker points in the thorax frame [m] at posture q: each landmark moved
        by its ``model.marker_offsets`` in its body's frame (the landmark where none)."""
        pin.framesForwardKinematics(self.pin_model, self.pin_data, self.to_pinocchio(q))
        offsets = self.model.marker_offsets
        return {c: self.pin_data.oMf[self._frame[c]].act(np.asarray(offsets.get(c, np.zeros(3)),
                                                                     dtype=float))
                for c in codes}

    def in_body_frame(self, q: np.ndarray, code: str, points: np.ndarray) -> np.ndarray:
        """Thorax-frame points (n, 3) [m] as offsets from landmark ``code`` in its body's frame
        at posture q (the inverse of ``marker_positions``)."""
        pin.framesForwardKinematics(self.pin_model, self.pin_data, self.to_pinocchio(q))
        placement = self.pin_data.oMf[self._frame[code]]
        return (np.asarray(points) - placement.translation) @ placement.rotation

    def constraints(self, q: np.ndarray) -> np.ndarray:
        """[Φ_TS, Φ_AI] (SPEC §1): zero when TS and AI lie on their ribcage ellipsoids."""
        points = self.landmark_positions(q, ("TS", "AI"))
        return np.array([self._ellipsoids[c].level(points[c]) for c in ("TS", "AI")])

    def constraint_jacobian(self, q: np.ndarray) -> np.ndarray:
        """J = ∂Φ/∂q (2 × 11) analytically: 2 (p - c)ᵀ E · ∂p/∂q with Pinocchio frame Jacobians."""
        return self.constraints_and_jacobian(q)[1]

    def constraints_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``constraints`` and ``constraint_jacobian`` at q from one kinematics pass (the same
        numbers: the pass's placements are those of ``landmark_positions``)."""
        pin.computeJointJacobians(self.pin_model, self.pin_data, self.to_pinocchio(q))
        pin.updateFramePlacements(self.pin_model, self.pin_data)  # of that pass's kinematics
        values, rows = np.empty(2), []
        for i, code in enumerate(("TS", "AI")):
            e = self._ellipsoids[code]
            p = self.pin_data.oMf[self._frame[code]].translation
            values[i] = e.level(p)
            jac = pin.getFrameJacobian(self.pin_model, self.pin_data, self._frame[code],
                                       pin.LOCAL_WORLD_ALIGNED)[:3]
            grad = 2.0 * (p - e.center) / e.semi_axes**2
            rows.append(self.from_pinocchio(grad @ jac))
        return values, np.array(rows)


def _same_tree(one: ShoulderModel, other: ShoulderModel) -> bool:
    """Whether the two models' URDFs differ only in numbers ``_replaced`` sets: the same
    coordinates (names, axes, ranges), joint stops and landmark bodies (a scaling keeps them)."""
    return (one.coordinates is other.coordinates and one.joint_stops is other.joint_stops
            and one.landmark_bodies == other.landmark_bodies)


def _replaced(template: pin.Model, model: ShoulderModel) -> pin.Model:
    """A copy of ``template`` (Skeleton's Pinocchio model of a model of the same tree) with
    ``model``'s joint and landmark placements and body inertias, the numbers its URDF writes
    (``num``) read as Pinocchio's URDF parser reads them: the placements of the parsed URDF to
    the last bit, the inertias to round-off (1e-14 relative; tests/test_skeleton.py)."""
    out = pin.Model(template)
    placements = body_placements(model)
    for body in BODIES[1:]:
        joints = [c.name for c in model.coordinates if c.body == body]
        xyz, rpy = placements[body]
        out.jointPlacements[out.getJointId(joints[0])] = pin.SE3(_urdf_rotation(_written(rpy)),
                                                                 _written(xyz))
        com, mass, inertia = body_inertial(model, body)
        (ixx, ixy, ixz), (_, iyy, iyz), (_, _, izz) = _written(inertia).reshape(3, 3)
        out.inertias[out.getJointId(joints[-1])] = pin.Inertia(
            float(_written(mass)[0]), _written(com),
            np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
    codes = tuple(model.landmarks)
    origins = _written([landmark_origin(model, code) for code in codes]).reshape(-1, 3)
    for code, origin in zip(codes, origins):
        place = pin.SE3(np.eye(3), origin)
        for name in (f"landmark_{code}_joint", f"landmark_{code}"):  # the fixed joint, its link
            index = out.getFrameId(name)
            frame = out.frames[index]
            frame.placement = place
            out.frames[index] = frame
    return out


def _written(values) -> np.ndarray:
    """The numbers as the URDF writes them (``num``: 10 significant digits) and reads them."""
    return np.array(num(values).split(), dtype=float)


def _urdf_rotation(rpy: np.ndarray) -> np.ndarray:
    """The rotation of a URDF origin's rpy as the URDF parser builds it: urdfdom's quaternion
    (``Rotation::setFromRPY``, normalised), then Eigen's matrix of it."""
    phi, the, psi = (float(v) / 2.0 for v in rpy)
    sr, cr, sp, cp = math.sin(phi), math.cos(phi), math.sin(the), math.cos(the)
    sy, cy = math.sin(psi), math.cos(psi)
    x = sr * cp * cy - cr * sp * sy
    y = cr * sp * cy + sr * cp * sy
    z = cr * cp * sy - sr * sp * cy
    w = cr * cp * cy + sr * sp * sy
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    return pin.Quaternion(w / norm, x / norm, y / norm, z / norm).matrix()


def minimum_norm_step(rows: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """The least-norm x with rows x = phi for rows (2, m): rowsᵀ (rows rowsᵀ)⁻¹ phi
    (``least_norm``), the pseudo-inverse's (``numpy.linalg.lstsq``) where the rows are (nearly)
    parallel or m < 2."""
    x, solved = least_norm(np.ascontiguousarray(rows, dtype=float),
                           np.asarray(phi, dtype=float))
    return x if solved else np.linalg.lstsq(rows, phi, rcond=None)[0]


@njit(cache=True)
def least_norm(rows: np.ndarray, phi: np.ndarray) -> tuple[np.ndarray, bool]:
    """rowsᵀ (rows rowsᵀ)⁻¹ phi for two rows (2, m), and whether they are independent enough
    (m >= 2, |rows rowsᵀ| > 1e-12 of the product of its diagonal); zeros where not."""
    a = b = c = 0.0
    for i in range(rows.shape[1]):
        a += rows[0, i] * rows[0, i]
        b += rows[0, i] * rows[1, i]
        c += rows[1, i] * rows[1, i]
    det = a * c - b * b
    x = np.zeros(rows.shape[1])
    if rows.shape[1] < 2 or not det > 1e-12 * a * c:
        return x, False
    y0, y1 = (c * phi[0] - b * phi[1]) / det, (a * phi[1] - b * phi[0]) / det
    for i in range(rows.shape[1]):
        x[i] = rows[0, i] * y0 + rows[1, i] * y1
    return x, True
