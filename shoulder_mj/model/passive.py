"""Passive joint structures: end stops of the elbow and forearm as smooth moments of their
coordinates (docs/passive.md), in the form of OpenSim's CoordinateLimitForce.

Beyond a limit the stop is a spring of stiffness K whose stiffness is switched on by a smooth
step over a transition w (quintic 10s³ - 15s⁴ + 6s⁵, s the penetration over w, so the moment is
twice continuously differentiable), with damping c switched on by the same step:

    M(q, q̇) = K (q_lo - q) S((q_lo - q)/w) - K (q - q_up) S((q - q_up)/w)
              - c q̇ [S((q_lo - q)/w) + S((q - q_up)/w)]          [N m]

M is a generalized force on the coordinate: positive at the lower stop (it pushes back toward the
range), negative at the upper one. Inverse dynamics subtracts it from the torques the muscles
must supply (`inverse_dynamics`).

A posture that rests on a stop (within STOP_CONTACT of a limit, or beyond it) does not say how
hard it is pressed into it: a stop this stiff spans its whole moment range within the angular
resolution of a measured or prescribed posture. Load sharing therefore lets a resting stop carry
any moment in its direction, an unknown reaction ≥ 0 (the rigid limit of the spring), exactly as
the thorax carries the scapula (`loadsharing`); MuJoCo simulates the same stops as its soft joint
limits (`export.mjcf`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from shoulder_mj.names import COORDINATES

STOP_CONTACT = np.radians(1.0)  # [rad] a posture this close to a limit rests on the stop


def smooth_step(s: np.ndarray) -> np.ndarray:
    """0 for s ≤ 0, 1 for s ≥ 1, 10s³ - 15s⁴ + 6s⁵ between (C² at both ends)."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 + s * (-15.0 + 6.0 * s))


@dataclass(frozen=True)
class JointStop:
    """The passive end stops of one coordinate: limits lower < upper [rad], stiffness
    [N m/rad], transition [rad], damping [N m s/rad], source of the numbers."""

    coordinate: str
    lower: float
    upper: float
    stiffness: float
    transition: float
    damping: float
    source: str

    def moment(self, q, qdot) -> np.ndarray:
        """M(q, q̇) [N m] (module docstring) at angles q [rad] and rates q̇ [rad/s]."""
        q, qdot = np.asarray(q, float), np.asarray(qdot, float)
        below, above = self.lower - q, q - self.upper
        on_lower = smooth_step(below / self.transition)
        on_upper = smooth_step(above / self.transition)
        return (self.stiffness * (below * on_lower - above * on_upper)
                - self.damping * qdot * (on_lower + on_upper))

    def resting(self, q: float) -> tuple[bool, bool]:
        """Whether posture angle q [rad] rests on the lower and on the upper stop."""
        return bool(q <= self.lower + STOP_CONTACT), bool(q >= self.upper - STOP_CONTACT)


def passive_moments(stops: Sequence[JointStop], q, qdot) -> np.ndarray:
    """Generalized passive forces [N m] in COORDINATES order for postures q (..., 11) [rad]
    and rates qdot (..., 11) [rad/s]; zero on coordinates without stops."""
    q, qdot = np.asarray(q, float), np.asarray(qdot, float)
    out = np.zeros(np.broadcast_shapes(q.shape, qdot.shape))
    for stop in stops:
        j = COORDINATES.index(stop.coordinate)
        out[..., j] = stop.moment(q[..., j], qdot[..., j])
    return out


def stop_directions(stops: Sequence[JointStop]) -> np.ndarray:
    """(11, 2 n_stops) generalized-force directions of the stop reactions: column 2k the lower
    stop of stops[k] (+1 on its coordinate), 2k+1 its upper stop (-1)."""
    out = np.zeros((len(COORDINATES), 2 * len(stops)))
    for k, stop in enumerate(stops):
        j = COORDINATES.index(stop.coordinate)
        out[j, 2 * k], out[j, 2 * k + 1] = 1.0, -1.0
    return out


def resting_stops(stops: Sequence[JointStop], q) -> np.ndarray:
    """(2 n_stops,) booleans: which stop reactions of `stop_directions` posture q (11,) rests on."""
    q = np.asarray(q, float)
    return np.array([side for stop in stops
                     for side in stop.resting(q[COORDINATES.index(stop.coordinate)])], dtype=bool)
