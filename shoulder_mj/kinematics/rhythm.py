"""Scapulohumeral rhythm and the standard motions (SPEC §4, thesis GUI option 1).

Rhythm: Ludewig PM, Phadke V, Braman JP, Hassett DR, Cieminski CJ, LaPrade RF (2009) Motion of
the shoulder complex during multiplanar humeral elevation. J Bone Joint Surg Am 91:378–389
(bone pins, n = 12, scapular-plane elevation; values of /work/shared/reference/kinematics.md):
clavicle and scapula angles relative to the thorax in the ISB sequences (Wu et al. 2005, Y-X-Z
for both) at 30, 60, 90 and 120° humerothoracic elevation. Each angle is fitted by a quadratic
least-squares polynomial in the elevation, which extrapolates it smoothly to 0 and 150°.

Mapping onto this model (docs/kinematics.md). The ISB frames (Wu et al. 2005) are built from
the model's own landmarks at the reference posture (``isb_frames``: thorax from IJ, PX, C7, T8;
clavicle from SC, AC and the thorax Y axis; scapula from AA, TS, AI) and carried rigidly by their
bodies. Signs for a right shoulder: clavicle R = Y(-retraction) X(-elevation) Z(+posterior
rotation); scapula R = Y(+internal rotation) X(-upward rotation) Z(+posterior tilt). The rest
posture q = 0 of the generic model IS the rhythm's absolute posture at 0° elevation: the
derivation (tools/derive_generic_model.py) puts the clavicle and scapula where
``girdle(0, absolute=True)`` finds them, the girdle closest to Ludewig's ISB angles on the
ribcage. The presets then apply the rhythm's changes from 0° to that rest posture, so they start
at q = 0 with the arm hanging (the GH Z-Y-Z singularity) and their absolute angles are
Ludewig's within the ribcage's reach (tests; docs/kinematics.md). The rhythm prescribes six
angles but the girdle has four degrees of freedom on the thorax: the girdle posture is the one
closest to the rhythm, minimising the sum of squared rotation angles between the rhythm's and
the model's clavicle and scapula frames subject to Φ_TS = Φ_AI = 0 (SPEC §1). The humerus is
elevated from its rest orientation about the horizontal thorax axis normal to the plane of
elevation, with no axial twist; the GH Z-Y-Z angles follow from R_scapula(q)ᵀ R_humerus. The
same rhythm serves all three planes.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin
from numpy.polynomial import chebyshev
from scipy.spatial.transform import Rotation

from shoulder_mj.choices import PRESETS
from shoulder_mj.errors import InvalidParameterError, SolverError
from shoulder_mj.kinematics.motion import INDEPENDENT, Motion, constrained_motion, quintic
from shoulder_mj.model.definition import ShoulderModel
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.scaling import Scaling, skeleton_of
from shoulder_mj.model.skeleton import Skeleton

LUDEWIG_2009_ELEVATION_DEG = (30.0, 60.0, 90.0, 120.0)
LUDEWIG_2009_DEG: dict[str, tuple[float, ...]] = {
    "clavicle_retraction": (24.6, 29.0, 32.0, 36.3),
    "clavicle_elevation": (11.5, 14.4, 15.5, 16.9),
    "clavicle_posterior_rotation": (1.9, 8.2, 15.2, 24.3),
    "scapula_internal_rotation": (38.5, 38.8, 39.0, 37.2),
    "scapula_upward_rotation": (15.5, 26.0, 34.4, 43.5),
    "scapula_posterior_tilt": (-11.2, -6.8, -2.8, 2.7),
}
"""Ludewig et al. 2009, scapular-plane elevation, ISB angles relative to the thorax [deg]."""

PATH_NODES = 40
"""Chebyshev nodes on which the rhythm's coordinates are interpolated along the elevation."""

_GIRDLE = np.arange(6)  # sc_* and ac_* coordinates
_GH = np.array([COORDINATES.index(c) for c in
                ("gh_plane_of_elevation", "gh_elevation", "gh_axial_rotation")])
_FOREARM = np.array([COORDINATES.index(c) for c in ("elbow_flexion", "forearm_pronation")])
_IND = np.array([COORDINATES.index(c) for c in INDEPENDENT])
_Z_PI = np.diag([-1.0, -1.0, 1.0])  # Rz(π): turns the model's Z(-Y)Z into a standard ZYZ


class LudewigRhythm:
    """The fitted rhythm: ISB clavicle and scapula angles [rad] as smooth functions of the
    humerothoracic elevation [rad]."""

    def __init__(self) -> None:
        elevation = np.radians(LUDEWIG_2009_ELEVATION_DEG)
        self.fits = {name: np.polynomial.Polynomial.fit(elevation, np.radians(values), 2)
                     for name, values in LUDEWIG_2009_DEG.items()}

    def angles(self, elevation: float) -> dict[str, float]:
        """The six ISB angles [rad] at ``elevation`` [rad]."""
        return {name: float(fit(elevation)) for name, fit in self.fits.items()}

    def clavicle_axial_change(self, elevation: float) -> float:
        """Clavicle posterior axial rotation [rad] as the change from 0° elevation: two
        landmarks cannot fix the clavicle's axial rotation, so its ISB frame takes the thorax
        Y axis at the reference posture (Wu et al. 2005) and only changes from it are defined."""
        fit = self.fits["clavicle_posterior_rotation"]
        return float(fit(elevation) - fit(0.0))

    def orientations(self, elevation: float) -> tuple[np.ndarray, np.ndarray]:
        """ISB clavicle and scapula frames relative to the ISB thorax frame, in its axes
        (right shoulder signs, module docstring)."""
        a = self.angles(elevation)
        clavicle = Rotation.from_euler("YXZ", [-a["clavicle_retraction"],
                                               -a["clavicle_elevation"],
                                               self.clavicle_axial_change(elevation)])
        scapula = Rotation.from_euler("YXZ", [a["scapula_internal_rotation"],
                                              -a["scapula_upward_rotation"],
                                              a["scapula_posterior_tilt"]])
        return clavicle.as_matrix(), scapula.as_matrix()


class RhythmMapping:
    """The rhythm carried onto the model's coordinates (module docstring)."""

    def __init__(self, skeleton: Skeleton, rhythm: LudewigRhythm | None = None):
        self.skeleton = skeleton
        self.rhythm = rhythm or LudewigRhythm()
        model = skeleton.pin_model
        self._frames = [model.getFrameId(b) for b in ("clavicle", "scapula")]
        self._reference = [skeleton.model.frames[b].rotation for b in ("clavicle", "scapula")]
        frames = isb_frames(skeleton.model.landmarks)
        self._thorax = frames["thorax"]
        self._rest = [frames["clavicle"], frames["scapula"]]  # ISB frames at q = 0

    def desired_frames(self, elevation: float, absolute: bool = False) -> list[np.ndarray]:
        """Clavicle and scapula body frames (thorax) the rhythm asks for at ``elevation``: its
        changes from 0° applied to the rest posture (which is the rhythm's absolute posture at
        0°, module docstring), or with ``absolute`` its ISB angles themselves."""
        start = self.rhythm.orientations(0.0)
        return [self._thorax @ isb @ (rest.T if absolute else zero.T @ self._thorax.T)
                @ reference for isb, zero, rest, reference
                in zip(self.rhythm.orientations(elevation), start, self._rest, self._reference)]

    def girdle(self, elevation: float, guess: np.ndarray | None = None,
               max_iterations: int = 50, absolute: bool = False) -> np.ndarray:
        """Coordinates (11,) with the girdle closest to the rhythm on the thorax: Gauss–Newton
        on the KKT system of min Σ |log(R_desiredᵀ R(q))|² s.t. Φ = 0, analytic Jacobians
        (Pinocchio frame Jacobians, SO(3) log Jacobian); other coordinates from ``guess``;
        ``absolute`` as in ``desired_frames``."""
        skeleton = self.skeleton
        model, data = skeleton.pin_model, skeleton.pin_data
        desired = self.desired_frames(elevation, absolute)
        q = np.zeros(len(COORDINATES)) if guess is None else np.array(guess, dtype=float)
        for _ in range(max_iterations):
            pin.computeJointJacobians(model, data, skeleton.to_pinocchio(q))
            pin.updateFramePlacements(model, data)
            errors, jacobians = [], []
            for frame, target in zip(self._frames, desired):
                error_rotation = target.T @ data.oMf[frame].rotation
                errors.append(pin.log3(error_rotation))
                local = pin.getFrameJacobian(model, data, frame, pin.LOCAL)[3:]
                jacobians.append(pin.Jlog3(error_rotation) @ skeleton.from_pinocchio(local.T).T)
            residual = np.concatenate(errors)
            jac = np.vstack(jacobians)[:, _GIRDLE]
            phi, constraint_jac = skeleton.constraints_and_jacobian(q)
            constraint_jac = constraint_jac[:, _GIRDLE]
            kkt = np.block([[jac.T @ jac, constraint_jac.T], [constraint_jac, np.zeros((2, 2))]])
            step = np.linalg.solve(kkt, np.concatenate([-jac.T @ residual, -phi]))[:6]
            q[_GIRDLE] += step
            if np.max(np.abs(step)) < 1e-13:
                return q
        raise SolverError(f"rhythm at {np.degrees(elevation):.1f}° elevation: the girdle "
                          f"closest to the rhythm did not converge in {max_iterations} steps")

    def implied_angles(self, q: np.ndarray) -> dict[str, float]:
        """The rhythm's six ISB angles [rad] that posture ``q`` represents (inverse mapping)."""
        pin.framesForwardKinematics(self.skeleton.pin_model, self.skeleton.pin_data,
                                    self.skeleton.to_pinocchio(q))
        isb = [self._thorax.T @ self.skeleton.pin_data.oMf[frame].rotation @ reference.T @ rest
               for frame, reference, rest in zip(self._frames, self._reference, self._rest)]
        return _isb_angles(*isb)

    def humerus_frame(self, plane_of_elevation: float, elevation: float) -> np.ndarray:
        """Humerus body frame (thorax) elevated by ``elevation`` from rest about the horizontal
        axis normal to the vertical plane at ``plane_of_elevation`` (0 = frontal, π/2 =
        sagittal)."""
        axis = np.array([np.sin(plane_of_elevation), -np.cos(plane_of_elevation), 0.0])
        return Rotation.from_rotvec(elevation * axis).as_matrix() \
            @ self.skeleton.model.frames["humerus"].rotation

    def coordinates(self, plane_of_elevation: float, elevation: float,
                    guess: np.ndarray | None = None) -> np.ndarray:
        """All coordinates (11,) at ``elevation``: girdle from the rhythm, GH Z-Y-Z angles from
        the humerus frame relative to the scapula, elbow extended and forearm neutral."""
        q = self.girdle(elevation, guess)
        q[_FOREARM] = 0.0  # elbow extended, forearm neutral
        frames = self.skeleton.model.frames
        pin.framesForwardKinematics(self.skeleton.pin_model, self.skeleton.pin_data,
                                    self.skeleton.to_pinocchio(q))
        scapula = self.skeleton.pin_data.oMf[self._frames[1]].rotation
        relative = (frames["humerus"].rotation.T @ frames["scapula"].rotation @ scapula.T
                    @ self.humerus_frame(plane_of_elevation, elevation))
        q[_GH] = gh_angles(relative)
        return q


def gh_angles(relative: np.ndarray) -> np.ndarray:
    """(plane of elevation, elevation, axial rotation) [rad] of R = Rz(p) R_-y(e) Rz(a), the
    humerus relative to its rest orientation in the scapula (SPEC §1); e in [0, π]. Singular at
    e = 0, where only p + a is defined."""
    return Rotation.from_matrix(_Z_PI @ relative @ _Z_PI).as_euler("ZYZ")


def scapular_plane(skeleton: Skeleton) -> float:
    """The model's scapular plane [rad from frontal toward anterior]: the horizontal direction
    of the scapular spine TS→AA at rest."""
    spine = skeleton.model.landmarks["AA"] - skeleton.model.landmarks["TS"]
    return float(np.arctan2(spine[1], spine[0]))


@dataclass(frozen=True, eq=False)
class ElevationPath:
    """The INDEPENDENT coordinates as Chebyshev interpolants of the humerothoracic elevation
    over ``domain`` [rad]; ``coefficients`` (PATH_NODES, 9) on [-1, 1]."""

    domain: tuple[float, float]
    coefficients: np.ndarray

    def evaluate(self, elevation: np.ndarray, order: int = 0) -> np.ndarray:
        """d^order q_independent / d elevation^order at ``elevation`` (n,) → (n, 9)."""
        lo, hi = self.domain
        scale = 2.0 / (hi - lo)
        u = scale * (np.asarray(elevation, dtype=float) - lo) - 1.0
        c = chebyshev.chebder(self.coefficients, order) * scale**order if order else \
            self.coefficients
        return chebyshev.chebval(u, c).T


def elevation_path(mapping: RhythmMapping, plane_of_elevation: float, start: float,
                   end: float) -> ElevationPath:
    """Interpolate the rhythm's independent coordinates at PATH_NODES Chebyshev points (first
    kind, so never at the GH singularity of a path starting at rest) between the elevations
    ``start`` and ``end`` [rad]; derivatives follow exactly from the interpolant."""
    lo, hi = sorted((float(start), float(end)))
    if hi - lo <= 0:
        raise InvalidParameterError(f"start and end elevation must differ, both are "
                                    f"{np.degrees(lo):.2f}°")
    nodes = np.sort(chebyshev.chebpts1(PATH_NODES))
    values, guess = [], None
    for u in nodes:
        guess = mapping.coordinates(plane_of_elevation, lo + (u + 1) * (hi - lo) / 2, guess)
        values.append(guess[_IND])
    values = np.array(values)
    gh = [INDEPENDENT.index(c) for c in COORDINATES if c.startswith("gh_")]
    values[:, gh] = np.unwrap(values[:, gh], axis=0)
    return ElevationPath((lo, hi), chebyshev.chebfit(nodes, values, PATH_NODES - 1))


def preset_motion(name: str, duration: float = 3.0, samples: int = 151, *,
                  model: ShoulderModel | Scaling | None = None, skeleton: Skeleton | None = None,
                  start_elevation: float = 0.0, end_elevation: float = np.radians(150.0)
                  ) -> Motion:
    """A standard motion (PRESETS) of `model` (default: the generic one; `skeleton`: its
    prebuilt Skeleton instead): the humerothoracic elevation follows a rest-to-rest quintic
    from ``start_elevation`` to ``end_elevation`` [rad] in ``duration`` [s]; the scapula and
    clavicle follow the Ludewig 2009 rhythm; ``samples`` samples, every one feasible."""
    if name not in PRESETS:
        raise InvalidParameterError(f"unknown motion preset {name!r}; known: "
                                    + ", ".join(PRESETS))
    if not (np.isfinite(duration) and duration > 0):
        raise InvalidParameterError(f"duration must be positive, got {duration} s")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2:
        raise InvalidParameterError(f"samples must be an integer >= 2, got {samples!r}")
    skeleton = skeleton_of(skeleton if skeleton is not None else model)
    preset = PRESETS[name]
    plane = scapular_plane(skeleton) if preset.plane_of_elevation is None \
        else preset.plane_of_elevation
    path = elevation_path(RhythmMapping(skeleton), plane, start_elevation, end_elevation)
    time = np.linspace(0.0, duration, samples)
    zero = np.zeros(1)
    elevation, rate, acceleration = (v[:, 0] for v in quintic(
        time, duration, np.array([start_elevation]), np.array([end_elevation]), zero, zero,
        zero, zero))
    first, second = path.evaluate(elevation, 1), path.evaluate(elevation, 2)
    return replace(constrained_motion(skeleton, time, path.evaluate(elevation),
                                      first * rate[:, None], second * rate[:, None] ** 2
                                      + first * acceleration[:, None]), source=name)


def girdle_rhythm(skeleton: Skeleton, elevation: np.ndarray) -> np.ndarray:
    """The INDEPENDENT coordinates (n, 9) [rad] of the rhythm's girdle at each humerothoracic
    ``elevation`` (n,) [rad] (the girdle part of the rhythm does not depend on the plane of
    elevation), e.g. as a prior for a poorly observed scapula."""
    elevation = np.asarray(elevation, dtype=float)
    top = max(float(elevation.max(initial=0.0)), np.radians(10.0))
    path = elevation_path(RhythmMapping(skeleton), 0.0, 0.0, top)
    return path.evaluate(elevation)


def clavicle_axial_rotation(skeleton: Skeleton, elevation: np.ndarray) -> np.ndarray:
    """sc_axial_rotation [rad] the rhythm gives at each humerothoracic ``elevation`` [rad], e.g.
    to prescribe the coordinate no marker sees in the multi-segment optimisation."""
    return girdle_rhythm(skeleton, elevation)[:, INDEPENDENT.index("sc_axial_rotation")]


def isb_frames(landmarks: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """ISB thorax, clavicle and scapula frames (Wu et al. 2005) from landmark positions [m]:
    rotations whose columns are the X (forward), Y (up), Z (right) axes in this model's thorax
    axes. The clavicle X axis is normal to its Z axis (SC→AC) and the thorax Y axis, so only
    the clavicle frame at the reference posture fixes its axial rotation."""
    lm = landmarks

    def frame(y: np.ndarray, z: np.ndarray) -> np.ndarray:
        z = z / np.linalg.norm(z)
        x = np.cross(y, z)
        x /= np.linalg.norm(x)
        return np.column_stack([x, np.cross(z, x), z])

    up = (lm["IJ"] + lm["C7"]) / 2 - (lm["PX"] + lm["T8"]) / 2
    up /= np.linalg.norm(up)
    thorax = frame(up, np.cross(lm["IJ"] - lm["C7"], up))
    spine = lm["AA"] - lm["TS"]
    forward = np.cross(spine, lm["AI"] - lm["TS"])  # normal to the AA, TS, AI plane
    scapula = frame(np.cross(spine, forward), spine)  # Y ⟂ Z, X; then X = Y × Z = forward
    return {"thorax": thorax, "clavicle": frame(up, lm["AC"] - lm["SC"]), "scapula": scapula}


def landmark_isb_angles(skeleton: Skeleton, q: np.ndarray) -> dict[str, float]:
    """The ISB angles [rad] measured from the landmarks at posture ``q`` alone (what a bone-pin
    or palpation study computes): clavicle retraction and elevation from SC→AC, the three
    scapula angles from AA, TS, AI. The clavicle's axial rotation is not in its landmarks."""
    frames = isb_frames(skeleton.landmark_positions(q))
    thorax = frames["thorax"]
    angles = _isb_angles(thorax.T @ frames["clavicle"], thorax.T @ frames["scapula"])
    del angles["clavicle_posterior_rotation"]
    return angles


def _isb_angles(clavicle: np.ndarray, scapula: np.ndarray) -> dict[str, float]:
    """The six rhythm angles [rad] of ISB clavicle and scapula rotations relative to the ISB
    thorax frame (Y-X-Z sequences, right shoulder signs)."""
    cy, cx, cz = Rotation.from_matrix(clavicle).as_euler("YXZ")
    sy, sx, sz = Rotation.from_matrix(scapula).as_euler("YXZ")
    return {"clavicle_retraction": -cy, "clavicle_elevation": -cx,
            "clavicle_posterior_rotation": cz, "scapula_internal_rotation": sy,
            "scapula_upward_rotation": -sx, "scapula_posterior_tilt": sz}
