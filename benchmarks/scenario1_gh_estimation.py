"""Scenario 1 of thesis ch. 4 (SPEC §4): GH estimated from skin markers with soft-tissue artefact.

A forward flexion (sagittal-flexion preset, 0 → 150° humerothoracic elevation in 3 s, 100 Hz)
gives every landmark; each of the 11 measured markers (IJ PX C7 T8 SC AC AA EM EL US RS) gets
a·sin(2π f t + φ) per axis, a ∈ [1, 3] cm, f ∈ (0, 4) Hz, φ ∈ [0, 2π) (seeded); GH is
removed and estimated by:
- Eq 4.3–4.5 per frame (``estimate_gh``: AC, AA, EM, EL);
- Eq 4.3–4.5 over the trial (``trial_circle_gh``: the markers and the result fitted over the
  trial);
- the model per frame: multi-segment IK (Eq 4.6) of SC AC AA EM EL US RS, no GH/TS/AI markers,
  thorax pose per frame, sc_axial_rotation 0 (what `ik` does with those markers);
- the trial model (``estimate_gh_trial``, the `ik` default), and the same without the rhythm;
- Rab et al. 2002 (``predict_gh_rab``: AC, AA, IJ, C7, PX, T8).
Printed: distance to the true GH [mm] and NRMSE (Eq 4.7) over the trials, the mean distance by
fifth of the movement, and the best estimator's error against the artefact amplitude.

Variants: "epicondyles only" (artefact on EM and EL alone, what the shift µ of Eq 4.5 is meant
to absorb), "growing" (amplitude rising linearly from 0 at the start to a at the end, the trend
of the thesis's Fig 4.3) and "off-rhythm" (the subject's girdle off the Ludewig rhythm the
estimator assumes: sc_elevation −5°, sc_protraction +5°, ac_upward_rotation −10°, the
scapula kept on the ribcage; GH 11 mm from the rhythm's on average).

Run: python benchmarks/scenario1_gh_estimation.py [--trials 20] [--variants ...] [--sweep-trials 5]
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

from shoulder_mj.kinematics.gh_centre import MODEL_MARKERS, estimate_gh_trial, trial_circle_gh
from shoulder_mj.kinematics.gh_estimation import (SubjectGeometry, estimate_gh, estimation_errors,
                                                  predict_gh_rab, soft_tissue_artefact)
from shoulder_mj.kinematics.multisegment_ik import MultiSegmentIK, thorax_pose
from shoulder_mj.kinematics.motion import (DEPENDENT, Motion, RangeWarning, landmark_trajectories,
                                           solve_dependent)
from shoulder_mj.io.markers import MarkerTrajectories
from shoulder_mj.model.definition import load_model
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.model.skeleton import Skeleton

MEASURED = ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL", "US", "RS")
VARIANTS = ("as specified", "epicondyles only", "growing", "off-rhythm")
OFF_RHYTHM_DEG = {"sc_elevation": -5.0, "sc_protraction": 5.0, "ac_upward_rotation": -10.0}
METHODS = {
    "per_frame": "Eq 4.3–4.5 per frame",
    "trial_circle": "Eq 4.3–4.5 over the trial",
    "model_per_frame": "model IK per frame, no GH/TS/AI",
    "trial_model_no_rhythm": "trial model, no rhythm",
    "trial_model": "trial model (`ik` default)",
    "rab2002": "Rab et al. 2002",
}
BEST = "trial_model"


def flexion(skeleton: Skeleton, variant: str, duration: float = 3.0, rate: float = 100.0
            ) -> Motion:
    """The scenario's motion; "off-rhythm" moves the girdle by OFF_RHYTHM_DEG and re-solves
    the dependent coordinates frame by frame (warm-started)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RangeWarning)  # gh_axial_rotation, see the README
        motion = preset_motion("sagittal-flexion", duration, int(duration * rate) + 1,
                               skeleton=skeleton)
    if variant != "off-rhythm":
        return motion
    q = motion.q.copy()
    for name, degrees in OFF_RHYTHM_DEG.items():
        q[:, COORDINATES.index(name)] += np.radians(degrees)
    dependent = [COORDINATES.index(c) for c in DEPENDENT]
    for i in range(len(q)):
        if i:
            q[i, dependent] = q[i - 1, dependent]
        q[i] = solve_dependent(skeleton, q[i], where=f"off-rhythm frame {i}")
    return Motion(motion.time, q, motion.qdot, motion.qddot)  # velocities unused here


def model_per_frame(markers: MarkerTrajectories, skeleton: Skeleton) -> tuple[np.ndarray, int]:
    """GH (n, 3) of the per-frame IK without GH/TS/AI, lab frame, and its unconverged frames."""
    pose = thorax_pose(markers, skeleton)
    thorax = pose.to_thorax(markers.subset(MODEL_MARKERS).positions)
    ik = MultiSegmentIK(skeleton, MODEL_MARKERS, displacement_tolerance=1e-4,
                        max_iterations=300)
    fit = ik.solve(markers.time, thorax)
    gh = np.array([skeleton.landmark_positions(qi, ("GH",))["GH"] for qi in fit.q])
    return pose.to_lab(gh[:, None])[:, 0], int(np.sum(~fit.converged))


def scenario(skeleton: Skeleton, motion: Motion, seed: int, variant: str = "as specified",
             scale: float = 1.0, methods=tuple(METHODS)) -> dict[str, np.ndarray]:
    """Distances [m] and NRMSE of ``methods`` for one seeded trial, artefact × ``scale``."""
    truth = landmark_trajectories(skeleton, motion, MEASURED + ("GH",))
    artefact = scale * soft_tissue_artefact(motion.time, len(MEASURED),
                                            np.random.default_rng(seed))
    if variant == "epicondyles only":
        artefact[:, [MEASURED.index(c) for c in MEASURED if c not in ("EM", "EL")]] = 0.0
    elif variant == "growing":
        artefact *= (motion.time / motion.time[-1])[:, None, None]
    noisy = {c: truth.marker(c) + artefact[:, j] for j, c in enumerate(MEASURED)}
    markers = MarkerTrajectories(MEASURED, motion.time,
                                 np.stack([noisy[c] for c in MEASURED], axis=1), truth.rate)
    lm = skeleton.model.landmarks
    estimators = {
        "per_frame": lambda: estimate_gh(
            noisy["AC"], noisy["AA"], noisy["EM"], noisy["EL"],
            SubjectGeometry.from_model(skeleton.model),
            first_guess=noisy["AC"][0] + lm["GH"] - lm["AC"]).gh,
        "trial_circle": lambda: trial_circle_gh(noisy["AC"], noisy["AA"], noisy["EM"],
                                                noisy["EL"], motion.time, skeleton),
        "model_per_frame": lambda: model_per_frame(markers, skeleton)[0],
        "trial_model_no_rhythm": lambda: estimate_gh_trial(markers, skeleton,
                                                           rhythm_weight=0.0).gh,
        "trial_model": lambda: estimate_gh_trial(markers, skeleton).gh,
        "rab2002": lambda: predict_gh_rab(noisy["AC"], noisy["AA"], noisy["IJ"], noisy["C7"],
                                          noisy["PX"], noisy["T8"],
                                          skeleton.model.subject["shoulder_width_m"]),
    }
    out = {}
    for name in methods:
        out[f"{name}_distance"], out[f"{name}_nrmse"] = estimation_errors(
            truth.marker("GH"), estimators[name]())
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    parser.add_argument("--sweep-trials", type=int, default=5,
                        help="seeds of the artefact-amplitude sweep (0: skip it)")
    args = parser.parse_args()
    skeleton = Skeleton(load_model())
    for variant in args.variants:
        motion = flexion(skeleton, variant)
        trials = [scenario(skeleton, motion, seed, variant) for seed in range(args.trials)]
        rab = np.mean([t["rab2002_distance"] for t in trials])
        print(f"\n## {variant}: {args.trials} seeded trials (seeds 0..{args.trials - 1}), "
              f"{motion.time.size} frames each")
        print("| method | mean distance [mm] | median of per-trial max [mm] | worst [mm] | "
              "median NRMSE | 5th-percentile NRMSE | Rab / method |")
        print("|---|---|---|---|---|---|---|")
        for name, label in METHODS.items():
            d = np.array([t[f"{name}_distance"] for t in trials]) * 1e3
            nrmse = np.concatenate([t[f"{name}_nrmse"] for t in trials])
            print(f"| {label} | {d.mean():.1f} | {np.median(d.max(axis=1)):.1f} | "
                  f"{d.max():.1f} | {np.median(nrmse):.2f} | {np.percentile(nrmse, 5):.2f} | "
                  f"{1e3 * rab / d.mean():.1f} |")
        print("\nmean distance [mm] by fifth of the movement (0-20 %, ..., 80-100 %):")
        for name in METHODS:
            d = np.array([t[f"{name}_distance"] for t in trials]) * 1e3
            fifths = [part.mean() for part in np.array_split(d, 5, axis=1)]
            print(f"  {name:22s} " + "  ".join(f"{v:5.1f}" for v in fifths))
    if args.sweep_trials:
        motion = flexion(skeleton, "as specified")
        methods = ("per_frame", BEST, "rab2002")
        print(f"\n## artefact amplitude sweep (as specified, a × scale, seeds "
              f"0..{args.sweep_trials - 1}): mean distance [mm]")
        print("| scale | mean amplitude [mm] | " + " | ".join(METHODS[m] for m in methods)
              + " |")
        print("|---|---|" + "---|" * len(methods))
        for scale in (0.1, 0.3, 1.0, 2.0):
            trials = [scenario(skeleton, motion, seed, scale=scale, methods=methods)
                      for seed in range(args.sweep_trials)]
            means = [1e3 * np.mean([t[f"{m}_distance"] for t in trials]) for m in methods]
            print(f"| {scale:g} | {20 * scale:g} | " + " | ".join(f"{v:.1f}" for v in means)
                  + " |")


if __name__ == "__main__":
    main()
