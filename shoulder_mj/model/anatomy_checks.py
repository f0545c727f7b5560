"""Plausibility checks of the muscle geometry along motions (issue 2): moment-arm continuity and
strings kept out of the bones (the fitted ribcage ellipsoid and the humeral head sphere)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from shoulder_mj.model.definition import ShoulderModel
from shoulder_mj.model.muscle_paths import MusclePaths

HEAD_CHECK_RADIUS = 0.022  # [m] Iannotti et al. 1992: 24 ± 2.1 mm, minus one SD


@dataclass(frozen=True)
class PathCheck:
    """Worst cases along a motion: depth [m] of any string inside the ribcage and the humeral
    head, and the largest moment-arm change [m] between successive samples, with the string."""

    ribcage_depth: float
    ribcage_string: str
    head_depth: float
    head_string: str
    largest_jump: float
    jump_string: str


def _string_segments(model: mujoco.MjModel, data: mujoco.MjData, tendon: int) -> np.ndarray:
    """Points along the straight parts of a string's path (arcs over an obstacle excluded: they
    lie on its surface)."""
    start, count = data.ten_wrapadr[tendon], data.ten_wrapnum[tendon]
    points = data.wrap_xpos.reshape(-1, 3)[start:start + count]
    objects = data.wrap_obj.ravel()[start:start + count]
    t = np.linspace(0.0, 1.0, 25)[:, None]
    parts = [points[i] + t * (points[i + 1] - points[i]) for i in range(count - 1)
             if not (objects[i] >= 0 and objects[i] == objects[i + 1])]
    return np.concatenate(parts)


def check_paths(model: ShoulderModel, paths: MusclePaths, q: np.ndarray) -> PathCheck:
    """Run the checks over postures q (n × 11, COORDINATES order)."""
    m, d = paths.mj_model, paths.mj_data
    humerus = m.body("humerus").id
    rib = model.ribcage
    rib_worst, head_worst = (-np.inf, ""), (-np.inf, "")
    arms = []
    for posture in q:
        arms.append(paths.moment_arms(posture))  # also computes the wrapped paths in d
        for t, name in zip(paths.string_tendons, paths.string_names):
            points = _string_segments(m, d, t)
            radial = np.linalg.norm((points - rib.center) / rib.semi_axes, axis=1)
            rib_depth = float(((1.0 - radial) * rib.semi_axes.min()).max())
            head_depth = float((HEAD_CHECK_RADIUS
                                - np.linalg.norm(points - d.xpos[humerus], axis=1)).max())
            rib_worst = max(rib_worst, (rib_depth, name))
            head_worst = max(head_worst, (head_depth, name))
    jumps = np.abs(np.diff(np.array(arms), axis=0)).max(axis=(0, 1))
    k = int(np.argmax(jumps))
    return PathCheck(*rib_worst, *head_worst, float(jumps[k]), paths.string_names[k])
