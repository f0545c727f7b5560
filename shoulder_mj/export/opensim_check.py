"""Cross-check of the ``.osim`` export in OpenSim 4.6 against our own kinematics (Pinocchio),
muscle paths (MuJoCo) and gravity torques (issue 14). Needs the ``opensim`` package (the
``[opensim]`` extra); nothing else in shoulder_mj imports this module.

The kinematic checks set all 11 coordinates in OpenSim to the same posture with the
scapulothoracic constraints switched off (so both sides see exactly the same coordinates), then
compare marker positions, musculotendon lengths, moment arms (OpenSim's ``computeMomentArm`` =
-∂L/∂q, our W) and the generalized gravity forces at zero speed (muscles disabled).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.dynamics.inverse_dynamics import InverseDynamics
from shoulder_mj.export.osim import GLIDED_LANDMARKS
from shoulder_mj.model.definition import ShoulderModel
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.names import COORDINATES
from shoulder_mj.model.skeleton import Skeleton


@dataclass(frozen=True)
class OpenSimAgreement:
    """Largest differences |OpenSim − shoulder_mj| over the postures: markers [m], gravity
    torques [N m], and per string the largest musculotendon-length and moment-arm (about any
    coordinate) differences [m]."""

    postures: int
    marker: float
    gravity_torque: float
    per_string: dict[str, tuple[float, float]]

    @property
    def length(self) -> float:
        return max(length for length, _ in self.per_string.values())

    @property
    def moment_arm(self) -> float:
        return max(arm for _, arm in self.per_string.values())

    def beyond(self, length: float, moment_arm: float) -> dict[str, tuple[float, float]]:
        """The strings whose length or moment-arm difference exceeds the bounds [m]."""
        return {n: (a, b) for n, (a, b) in self.per_string.items()
                if a > length or b > moment_arm}


def _opensim():
    try:
        import opensim
    except ImportError as error:  # pragma: no cover - exercised where opensim is missing
        raise InvalidParameterError("the OpenSim cross-check needs the 'opensim' package: "
                                    "pip install 'shoulder_mj[opensim]'") from error
    return opensim


def load_unconstrained(osim_path: str | Path):
    """The exported model in OpenSim with its scapulothoracic constraints off and muscles not
    applying force; returns (model, state)."""
    osim = _opensim()
    model = osim.Model(str(osim_path))
    for i in range(model.getConstraintSet().getSize()):
        model.getConstraintSet().get(i).set_isEnforced(False)
    for i in range(model.getMuscles().getSize()):
        model.getMuscles().get(i).set_appliesForce(False)
    state = model.initSystem()
    return model, state


def assemble_on_ribcage(omodel, state, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """OpenSim's 11 coordinates [rad] and its TS, AI markers (2, 3) [m] after it assembles the
    exported model (constraints on) with the nine INDEPENDENT coordinates locked at q (11,)
    [rad]: ac_tilt, ac_protraction and the gliders' coordinates solved from them, starting from
    the state's values."""
    from shoulder_mj.kinematics.motion import INDEPENDENT

    coordinates = [omodel.getCoordinateSet().get(name) for name in COORDINATES]
    for name, coordinate, value in zip(COORDINATES, coordinates, q):
        if name in INDEPENDENT:
            coordinate.setLocked(state, False)
            coordinate.setValue(state, float(value), False)
            coordinate.setLocked(state, True)
    omodel.assemble(state)
    omodel.realizePosition(state)
    markers = [omodel.getMarkerSet().get(code).getLocationInGround(state).to_numpy()
               for code in GLIDED_LANDMARKS]
    return np.array([c.getValue(state) for c in coordinates]), np.array(markers)


def compare_with_opensim(model: ShoulderModel, osim_path: str | Path, mjcf_path: str | Path,
                         postures: np.ndarray) -> OpenSimAgreement:
    """Markers, lengths, moment arms and gravity torques at each posture (n, 11) [rad]."""
    osim = _opensim()
    omodel, state = load_unconstrained(osim_path)
    skeleton, paths = Skeleton(model), MusclePaths.from_file(mjcf_path)
    gravity = InverseDynamics(skeleton)
    coordinates = [omodel.getCoordinateSet().get(name) for name in COORDINATES]
    muscles = [omodel.getMuscles().get(name) for name in paths.string_names]
    markers = {code: omodel.getMarkerSet().get(code) for code in model.landmarks}
    solver = osim.InverseDynamicsSolver(omodel)
    order = speed_indices(omodel, state)
    worst_marker = worst_torque = 0.0
    length_error = np.zeros(len(muscles))
    arm_error = np.zeros(len(muscles))
    postures = np.atleast_2d(postures)
    zero = np.zeros_like(postures)
    ours_torque = gravity.along(np.arange(len(postures), dtype=float), postures, zero,
                                zero).torques
    for k, q in enumerate(postures):
        for coordinate, value in zip(coordinates, q):
            coordinate.setValue(state, float(value), False)
        omodel.realizeAcceleration(state)
        ours = skeleton.landmark_positions(q)
        for code, marker in markers.items():
            p = marker.getLocationInGround(state)
            error = np.linalg.norm(np.array([p.get(i) for i in range(3)]) - ours[code])
            worst_marker = max(worst_marker, float(error))
        their_lengths, their_arms = string_paths(state, muscles, coordinates)
        length_error = np.maximum(length_error, np.abs(their_lengths - paths.lengths(q)))
        arm_error = np.maximum(arm_error, np.abs(their_arms - paths.moment_arms(q)).max(axis=0))
        torques = solver.solve(state, osim.Vector(state.getNU(), 0.0))
        theirs = np.array([torques.get(int(i)) for i in order])
        worst_torque = max(worst_torque, float(np.abs(theirs - ours_torque[k]).max()))
    per_string = {name: (float(a), float(b))
                  for name, a, b in zip(paths.string_names, length_error, arm_error)}
    return OpenSimAgreement(len(postures), worst_marker, worst_torque, per_string)


def string_paths(state, muscles: list, coordinates: list) -> tuple[np.ndarray, np.ndarray]:
    """OpenSim's musculotendon lengths (n_strings,) [m] and moment arms (11, n_strings) [m]
    (``computeMomentArm``) at the state's posture."""
    lengths = np.array([muscle.getLength(state) for muscle in muscles])
    arms = np.array([[muscle.computeMomentArm(state, c) for muscle in muscles]
                     for c in coordinates])
    return lengths, arms


def speed_indices(omodel, state) -> np.ndarray:
    """Index of each coordinate (COORDINATES order) in OpenSim's mobility (u) order, found by
    setting one speed at a time."""
    out = np.empty(len(COORDINATES), dtype=int)
    for i, name in enumerate(COORDINATES):
        speeds = state.updU()
        for k in range(state.getNU()):
            speeds.set(k, 0.0)
        omodel.getCoordinateSet().get(name).setSpeedValue(state, 1.0)
        u = state.getU()
        out[i] = int(np.argmax([abs(u.get(k)) for k in range(state.getNU())]))
    speeds = state.updU()
    for k in range(state.getNU()):
        speeds.set(k, 0.0)
    return out
