"""Muscle strings: each group's 1..20 strings spread over its origin and insertion regions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shoulder_mj.model.definition import MuscleGroup, PathItem, ShoulderModel


@dataclass(frozen=True)
class MuscleString:
    """One massless string `<group>_<k>` with its per-string parameters (SPEC §2: a string's
    PCSA is its group's divided by the number of strings)."""

    name: str
    group: MuscleGroup
    index: int
    origin: np.ndarray  # thorax frame, reference posture
    insertion: np.ndarray
    path: tuple[PathItem, ...]
    pcsa_cm2: float
    max_force: float  # [N]


def muscle_strings(model: ShoulderModel, counts: dict[str, int]) -> list[MuscleString]:
    """All strings, grouped in MUSCLE_GROUPS order, k = 1..n."""
    out = []
    for name, group in model.muscles.items():
        n = counts[name]
        origins, insertions = group.origin.sample(n), group.insertion.sample(n)
        for k in range(n):
            out.append(MuscleString(f"{name}_{k + 1}", group, k + 1, origins[k], insertions[k],
                                    group.path, group.pcsa_cm2 / n, group.max_isometric_force / n))
    return out
