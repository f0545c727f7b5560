"""Muscle string paths in MuJoCo: lengths and moment arms (SPEC §2: W = -∂L/∂q; MuJoCo's
tendon Jacobian is +∂L/∂q, TOOLCHAIN.md)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.names import COORDINATES


class MusclePaths:
    """String lengths [m] and moment arms [m] of an exported MJCF model, q in COORDINATES order."""

    def __init__(self, mj_model: mujoco.MjModel):
        self.mj_model = mj_model
        self.mj_data = mujoco.MjData(mj_model)
        self.qpos_index = np.array([mj_model.joint(n).qposadr[0] for n in COORDINATES])
        self.dof_index = np.array([mj_model.joint(n).dofadr[0] for n in COORDINATES])
        # the muscle strings: the actuated tendons (the exporter writes them first; the
        # scapulothoracic equality tendons follow)
        self.string_tendons = np.array([mj_model.actuator_trnid[i, 0] for i in range(mj_model.nu)
                                        if mj_model.actuator_trntype[i]
                                        == mujoco.mjtTrn.mjTRN_TENDON], dtype=int)
        self.string_names = tuple(mj_model.tendon(i).name for i in self.string_tendons)
        self._dense = np.zeros((mj_model.ntendon, mj_model.nv))

    @classmethod
    def from_file(cls, path) -> MusclePaths:
        return cls(mujoco.MjModel.from_xml_path(str(path)))

    def _set(self, q: np.ndarray) -> None:
        q = np.asarray(q, dtype=float)
        if q.shape != (len(COORDINATES),):
            raise InvalidParameterError(f"posture must have {len(COORDINATES)} coordinates "
                                        f"({', '.join(COORDINATES)}), got shape {q.shape}")
        self.mj_data.qpos[:] = 0.0
        self.mj_data.qpos[self.qpos_index] = q
        mujoco.mj_kinematics(self.mj_model, self.mj_data)
        mujoco.mj_comPos(self.mj_model, self.mj_data)
        mujoco.mj_tendon(self.mj_model, self.mj_data)

    def lengths(self, q: np.ndarray) -> np.ndarray:
        """String lengths L(q) [m], one per string (string_names order)."""
        self._set(q)
        return self.mj_data.ten_length[self.string_tendons]

    def moment_arms(self, q: np.ndarray) -> np.ndarray:
        """W(q) = -∂L/∂q (11 × n_strings) [m]: a tension f ≥ 0 gives joint torques W f."""
        self._set(q)
        m = self.mj_model
        mujoco.mju_sparse2dense(self._dense, self.mj_data.ten_J, m.ten_J_rownnz, m.ten_J_rowadr,
                                m.ten_J_colind)
        return -self._dense[np.ix_(self.string_tendons, self.dof_index)].T

    def excursion_moment_arms(self, q: np.ndarray, step: float = 1e-6) -> np.ndarray:
        """Tendon-excursion moment arms -ΔL/Δq by central differences (11 × n_strings)."""
        out = np.empty((len(COORDINATES), len(self.string_names)))
        for i in range(len(COORDINATES)):
            dq = np.zeros(len(COORDINATES))
            dq[i] = step
            out[i] = -(self.lengths(q + dq) - self.lengths(q - dq)) / (2 * step)
        return out


@dataclass(frozen=True)
class MomentArmSweep:
    """Moment arms [m] and lengths [m] of a group's strings over one coordinate's sweep."""

    muscle: str
    coordinate: str
    angles: np.ndarray  # [rad]
    strings: tuple[str, ...]
    lengths: np.ndarray  # (steps, n_strings)
    moment_arms: np.ndarray  # geometric, from the tendon Jacobian
    excursion_moment_arms: np.ndarray

    @property
    def group_mean(self) -> np.ndarray:
        return self.moment_arms.mean(axis=1)

    @property
    def largest_jump(self) -> float:
        """Largest change of any string's moment arm between successive postures [m]."""
        return float(np.abs(np.diff(self.moment_arms, axis=0)).max()) if len(self.angles) > 1 \
            else 0.0


def sweep(paths: MusclePaths, muscle: str, coordinate: str, start: float, stop: float,
          steps: int, posture: np.ndarray | None = None) -> MomentArmSweep:
    """Sweep `coordinate` from start to stop [rad] with the others at `posture` (default rest)."""
    strings = tuple(s for s in paths.string_names if s.rsplit("_", 1)[0] == muscle)
    if not strings:
        groups = sorted({s.rsplit("_", 1)[0] for s in paths.string_names})
        raise InvalidParameterError(f"unknown muscle '{muscle}'; known: {', '.join(groups)}")
    if coordinate not in COORDINATES:
        raise InvalidParameterError(f"unknown coordinate '{coordinate}'; known: "
                                    + ", ".join(COORDINATES))
    if steps < 1:
        raise InvalidParameterError(f"steps must be at least 1, got {steps}")
    columns = [paths.string_names.index(s) for s in strings]
    i = COORDINATES.index(coordinate)
    base = np.zeros(len(COORDINATES)) if posture is None else np.asarray(posture, float)
    angles = np.linspace(start, stop, steps)
    lengths, arms, excursion = [], [], []
    for angle in angles:
        q = base.copy()
        q[i] = angle
        lengths.append(paths.lengths(q)[columns])
        arms.append(paths.moment_arms(q)[i, columns])
        excursion.append(paths.excursion_moment_arms(q)[i, columns])
    return MomentArmSweep(muscle, coordinate, angles, strings, np.array(lengths), np.array(arms),
                          np.array(excursion))
