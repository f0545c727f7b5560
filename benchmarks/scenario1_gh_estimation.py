"""Scenario 1 of thesis ch. 4 (SPEC §4): GH estimated from skin markers with soft-tissue artefact.

A forward flexion (sagittal-flexion preset, 0 → 150° humerothoracic elevation in 3 s, 100 Hz)
gives every landmark; each of the 11 measured markers (IJ PX C7 T8 SC AC AA EM EL US RS) gets
a·sin(2π f t + φ) per axis, a ∈ [1, 3] cm, f ∈ (0, 4) Hz, φ ∈ [0, 2π) (seeded); GH is
removed and estimated by our method (Eq 4.3–4.5: AC, AA, EM, EL) and by the predictive offset
of Rab et al. 2002 (AC, AA, IJ, C7, PX, T8). Printed: distance to the true GH [mm] and NRMSE
(Eq 4.7) over the trials, and the distance by fifth of the movement.

Two variants put the thesis's setting in context: "epicondyles only" (artefact on EM and EL,
what the shift µ of Eq 4.5 is meant to absorb) and "growing" (amplitude rising linearly from
0 at the start to a at the end, the trend of the thesis's Fig 4.3).

Run: python benchmarks/scenario1_gh_estimation.py [--trials 20]
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

from shoulder_mj.gh_estimation import (SubjectGeometry, estimate_gh, estimation_errors,
                                       predict_gh_rab, soft_tissue_artefact)
from shoulder_mj.kinematics import RangeWarning, landmark_trajectories
from shoulder_mj.model import load_model
from shoulder_mj.rhythm import preset_motion
from shoulder_mj.skeleton import Skeleton

MEASURED = ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL", "US", "RS")
VARIANTS = ("as specified", "epicondyles only", "growing")


def scenario(skeleton: Skeleton, seed: int, variant: str = "as specified",
             duration: float = 3.0, rate: float = 100.0) -> dict[str, np.ndarray]:
    """Distances [m] and NRMSE of both methods for one seeded trial."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RangeWarning)  # gh_axial_rotation, see the README
        motion = preset_motion("sagittal-flexion", duration, int(duration * rate) + 1,
                               skeleton=skeleton)
    truth = landmark_trajectories(skeleton, motion, MEASURED + ("GH",))
    artefact = soft_tissue_artefact(motion.time, len(MEASURED), np.random.default_rng(seed))
    if variant == "epicondyles only":
        artefact[:, [MEASURED.index(c) for c in MEASURED if c not in ("EM", "EL")]] = 0.0
    elif variant == "growing":
        artefact *= (motion.time / duration)[:, None, None]
    noisy = {c: truth.marker(c) + artefact[:, j] for j, c in enumerate(MEASURED)}
    gh = truth.marker("GH")
    ours = estimate_gh(noisy["AC"], noisy["AA"], noisy["EM"], noisy["EL"],
                       SubjectGeometry.from_model(skeleton.model),
                       first_guess=noisy["AC"][0] + skeleton.model.landmarks["GH"]
                       - skeleton.model.landmarks["AC"]).gh
    rab = predict_gh_rab(noisy["AC"], noisy["AA"], noisy["IJ"], noisy["C7"], noisy["PX"],
                         noisy["T8"], skeleton.model.subject["shoulder_width_m"])
    out = {}
    for name, estimate in (("ours", ours), ("rab2002", rab)):
        out[f"{name}_distance"], out[f"{name}_nrmse"] = estimation_errors(gh, estimate)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20)
    args = parser.parse_args()
    skeleton = Skeleton(load_model())
    for variant in VARIANTS:
        trials = [scenario(skeleton, seed, variant) for seed in range(args.trials)]
        print(f"\n## {variant}: {args.trials} seeded trials (seeds 0..{args.trials - 1}), "
              "301 frames each")
        print("| method | mean distance [mm] | median of per-trial max [mm] | worst [mm] | "
              "median NRMSE | 5th-percentile NRMSE |")
        print("|---|---|---|---|---|---|")
        for name, label in (("ours", "ours (Eq 4.3–4.5)"), ("rab2002", "Rab et al. 2002")):
            d = np.array([t[f"{name}_distance"] for t in trials]) * 1e3
            nrmse = np.concatenate([t[f"{name}_nrmse"] for t in trials])
            print(f"| {label} | {d.mean():.1f} | {np.median(d.max(axis=1)):.1f} | "
                  f"{d.max():.1f} | {np.median(nrmse):.2f} | {np.percentile(nrmse, 5):.2f} |")
        print("mean distance [mm] by fifth of the movement (0-20 %, ..., 80-100 %):")
        for name in ("ours", "rab2002"):
            d = np.array([t[f"{name}_distance"] for t in trials]) * 1e3
            fifths = [part.mean() for part in np.array_split(d, 5, axis=1)]
            print(f"  {name:8s} " + "  ".join(f"{v:5.1f}" for v in fifths))


if __name__ == "__main__":
    main()
