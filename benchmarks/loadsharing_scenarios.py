"""SLS vs EALS (synthetic EMG) for forward flexion and scapular-plane abduction with 2 kg in the
hand and the elbow flexed 90° (the thesis's EMG trials, section 6.2.2), and the generic
abduction joint reaction at 20/60/90/120/148° with the elbow extended, unloaded and with 2 kg in
the hand, without reserves (issue 5 and issue 11 closing numbers).

    python benchmarks/loadsharing_scenarios.py
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from shoulder_mj.export import MJCF_FILE, export_model
from shoulder_mj.dynamics.loadsharing import LoadSharing, emg_tendon_forces, string_lengths
from shoulder_mj.model.definition import load_model
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.workflows.synthetic_emg import synthetic_excitations

ELBOW = COORDINATES.index("elbow_flexion")


def group_force(result, group: str) -> np.ndarray:
    return result.group_forces[:, result.groups.index(group)]


def describe(label: str, result) -> str:
    s = result.summary()
    co = np.minimum(group_force(result, "biceps_long"), group_force(result, "triceps_long"))
    eps = "" if result.epsilon is None else f", epsilon {np.max(result.epsilon):.3f}"
    return (f"{label:32s} peak JRF {s['jrf_peak_n']:6.0f} N ({100 * s['jrf_peak_bw']:4.0f} % BW) "
            f"at {s['jrf_peak_elevation_deg']:5.1f}°; biceps/triceps long co-contraction "
            f"(mean of the smaller) {co.mean():5.1f} N; SR {s['stability_ratio_min']:.2f}.."
            f"{s['stability_ratio_max']:.2f}{eps}")


def jrf_table(result) -> None:
    elevation = np.degrees(result.elevation)
    for angle in (20, 60, 90, 120, 148):
        i = int(np.argmin(np.abs(elevation - angle)))
        share = 100 * result.jrf[i] / result.body_weight
        print(f"  {angle:3d}°  {result.jrf[i]:6.0f} N  {share:5.1f} % BW")


def elbow_muscles(model) -> list[str]:
    """Groups inserting on the forearm: every muscle crossing the elbow."""
    return [g for g, m in model.muscles.items() if m.insertion.body in ("ulna", "radius")]


def main() -> None:
    warnings.simplefilter("ignore", RuntimeWarning)
    model = load_model()
    skeleton = Skeleton(model)
    paths = MusclePaths.from_file(export_model(model, "out/loadsharing_scenarios")[MJCF_FILE])
    generic = LoadSharing(model, paths, skeleton)
    motion = preset_motion("scapular-abduction", skeleton=skeleton)
    args = (motion.time, motion.q, motion.qdot, motion.qddot)
    loaded = LoadSharing(model, paths, skeleton, hand_load_kg=2.0)
    for label, sharing in (("no load", generic), ("2 kg in the hand", loaded)):
        result = sharing.sls(*args, strict=False)
        solved = sum(status == "solved" for status in result.status)
        print(f"Generic scapular-plane abduction, elbow extended, SLS without reserves, {label}: "
              f"{solved}/{len(result.status)} frames solved (humerothoracic elevation):")
        jrf_table(result)
        print(describe("  whole motion", result))
        print("  largest force of a muscle crossing the elbow: " + ", ".join(
            f"{g} {group_force(result, g).max():.1f} N" for g in elbow_muscles(model)
            if group_force(result, g).max() > 1.0))
    for name in ("sagittal-flexion", "scapular-abduction"):
        motion = preset_motion(name, skeleton=skeleton)
        q = motion.q.copy()
        q[:, ELBOW] = np.pi / 2  # elbow flexed 90°: no constraint involves it
        motion = dataclasses.replace(motion, q=q)
        args = (motion.time, motion.q, motion.qdot, motion.qddot)
        sls = loaded.sls(*args, strict=False)
        print(f"\n{name}, 2 kg, elbow 90°: {len(sls.failures)} failed SLS frames")
        print(describe("  SLS", sls))
        lengths = string_lengths(paths, motion.q)
        excitation = synthetic_excitations(sls, model, lengths, seed=1)
        u = {g: excitation.column(g) for g in excitation.columns[1:] if not g.endswith("_std")}
        tendon = emg_tendon_forces(model, motion.time, paths.string_names, lengths, u)
        eals = loaded.eals(*args, tendon, strict=False)
        print(describe("  EALS (synthetic EMG)", eals))


if __name__ == "__main__":
    main()
