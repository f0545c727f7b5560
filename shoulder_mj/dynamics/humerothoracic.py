"""Moment arms about the humerothoracic axes, as cadaver and imaging studies measure them (tendon
excursion for a rotation of the arm about a thorax-fixed axis through GH), beside the coordinate
moment arms of `MusclePaths.moment_arms` (issue 11; docs/passive.md).

For a string of unit tension, M_GH is the moment about GH of its forces on the arm (humerus,
ulna, radius; `joint_reaction.ArmStringForces`); by virtual work r_u = M_GH · u = -dL/dθ for a
rigid rotation θ of the arm about u. Axes: elevation (abduction or flexion), the horizontal
normal of the motion's vertical plane, oriented so that + raises the arm; external rotation,
about the humeral shaft HU→GH taken negative (ISB internal rotation is + about GH - HU).
"""

from __future__ import annotations

import numpy as np

from shoulder_mj.dynamics.joint_reaction import ArmStringForces
from shoulder_mj.model.muscle_paths import MusclePaths


def elevation_axis(plane_of_elevation: float) -> np.ndarray:
    """Unit axis (thorax) of elevation in the vertical plane at `plane_of_elevation` [rad from
    the frontal plane toward anterior]: h × z, h the plane's horizontal direction."""
    h = np.array([np.cos(plane_of_elevation), np.sin(plane_of_elevation), 0.0])
    return np.cross(h, [0.0, 0.0, 1.0])


class HumerothoracicMomentArms:
    """Per-string moment arms [m] about the humerothoracic axes at postures of `paths`."""

    def __init__(self, paths: MusclePaths):
        self.paths = paths
        self.forces = ArmStringForces(paths.mj_model)
        model = paths.mj_model
        self._sites = {c: model.site(f"landmark_{c}").id for c in ("GH", "HU")}

    def __call__(self, q: np.ndarray, axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(elevation about `axis` [thorax unit vector], external rotation), each (n_strings,)."""
        self.paths.moment_arms(q)  # leaves the path points of q in mj_data
        sites = self.paths.mj_data.site_xpos
        gh, hu = sites[self._sites["GH"]], sites[self._sites["HU"]]
        shaft = (gh - hu) / np.linalg.norm(gh - hu)
        moments = self.forces(self.paths.mj_data).moment_about(gh)
        return moments @ np.asarray(axis, float), -(moments @ shaft)
