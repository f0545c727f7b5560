"""Scenario 1 of thesis ch. 4 as written (section 4.2.5, SPEC §4): GH from skin markers with
soft-tissue artefact.

A forward flexion (sagittal-flexion preset, 0 → 150° humerothoracic elevation in 3 s, 100 Hz)
gives every landmark; each of the 11 measured markers (IJ PX C7 T8 SC AC AA EM EL US RS) gets
a·sin(2π f t + φ) per axis, a uniform in [1, 3] cm, f uniform in (0, 4) Hz, φ uniform in
[0, 2π) (``numpy.random.default_rng(seed)``); GH is removed and estimated by
- the trial model (``estimate_gh_trial``, the `ik` default);
- Eq 4.3–4.5 per frame (``estimate_gh``: AC, AA, EM, EL);
- Rab et al. 2002 (``predict_gh_rab``: AC, AA, IJ, C7, PX, T8);
- functional: ``sphere_fit`` of EM and EL in the thorax frame (the thorax pose per frame from
  IJ, PX, C7, T8). No marker set here tracks the scapula (AC and AA alone), so the centre is
  fixed in the thorax, which GH is not: the rhythm moves it (printed).
Printed: the distance to the true GH [mm] over every frame of every trial (mean, median, 95th
percentile, worst) as written, and with every artefact at f = 4 Hz (the fixed-frequency
reading, a second row); then the trial model's and the per-frame error against the artefact's
frequency: every component at one f, and f uniform in (f_low, 4) Hz.

Run: python benchmarks/scenario1_gh_estimation.py [--trials 20] [--sweep-trials 5]
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

from shoulder_mj.io.markers import MarkerTrajectories
from shoulder_mj.kinematics.gh_centre import estimate_gh_trial
from shoulder_mj.kinematics.gh_estimation import (SubjectGeometry, estimate_gh, predict_gh_rab,
                                                  soft_tissue_artefact, sphere_fit)
from shoulder_mj.kinematics.motion import Motion, RangeWarning, landmark_trajectories
from shoulder_mj.kinematics.multisegment_ik import thorax_pose
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.model.definition import load_model
from shoulder_mj.model.skeleton import Skeleton

MEASURED = ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL", "US", "RS")
METHODS = {
    "trial_model": "trial model (`ik` default)",
    "per_frame": "Eq 4.3–4.5 per frame",
    "rab2002": "Rab et al. 2002",
    "functional": "sphere fit of EM, EL in the thorax",
}
AS_WRITTEN = (0.0, 4.0)
"""f uniform in (0, 4) Hz: the thesis's "ω … smaller than 4 Hz"."""
FIXED = (4.0, 4.0)
"""Every component at f = 4 Hz: the fixed-frequency reading (a second row, not the scenario)."""


def flexion(skeleton: Skeleton, duration: float = 3.0, rate: float = 100.0) -> Motion:
    """The scenario's motion: sagittal flexion 0 → 150° in ``duration`` s at ``rate`` Hz."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RangeWarning)  # gh_axial_rotation, see the README
        return preset_motion("sagittal-flexion", duration, int(duration * rate) + 1,
                             skeleton=skeleton)


def functional_gh(markers: MarkerTrajectories, skeleton: Skeleton) -> np.ndarray:
    """GH (n, 3) [m]: the one thorax-fixed centre of EM and EL (``sphere_fit``), in the lab."""
    pose = thorax_pose(markers, skeleton)
    centre, _ = sphere_fit(pose.to_thorax(markers.subset(("EM", "EL")).positions))
    return pose.to_lab(np.broadcast_to(centre, (markers.time.size, 1, 3)))[:, 0]


def scenario(skeleton: Skeleton, motion: Motion, seed: int,
             frequency: tuple[float, float] = AS_WRITTEN, methods=tuple(METHODS)
             ) -> dict[str, np.ndarray]:
    """Distance [m] per frame (n,) of each of ``methods`` for one seeded trial."""
    truth = landmark_trajectories(skeleton, motion, MEASURED + ("GH",))
    artefact = soft_tissue_artefact(motion.time, len(MEASURED), np.random.default_rng(seed),
                                    frequency=frequency)
    markers = MarkerTrajectories(MEASURED, motion.time,
                                 truth.positions[:, :len(MEASURED)] + artefact, truth.rate)
    m = {c: markers.marker(c) for c in MEASURED}
    lm = skeleton.model.landmarks
    estimators = {
        "trial_model": lambda: estimate_gh_trial(markers, skeleton).gh,
        "per_frame": lambda: estimate_gh(m["AC"], m["AA"], m["EM"], m["EL"],
                                         SubjectGeometry.from_model(skeleton.model),
                                         first_guess=m["AC"][0] + lm["GH"] - lm["AC"]).gh,
        "rab2002": lambda: predict_gh_rab(m["AC"], m["AA"], m["IJ"], m["C7"], m["PX"], m["T8"],
                                          skeleton.model.subject["shoulder_width_m"]),
        "functional": lambda: functional_gh(markers, skeleton),
    }
    return {name: np.linalg.norm(estimators[name]() - truth.marker("GH"), axis=1)
            for name in methods}


def distribution_table(skeleton: Skeleton, motion: Motion, seeds: range) -> None:
    """The distance's distribution over every frame of every seed, as written and fixed."""
    print(f"\n## {len(seeds)} seeded trials (seeds {seeds[0]}..{seeds[-1]}), "
          f"{motion.time.size} frames each: distance to the true GH [mm] over all frames")
    print("| artefact frequency | method | mean | median | 95th percentile | worst | "
          "per-trial means, lowest–highest |")
    print("|---|---|---|---|---|---|---|")
    for label, frequency in (("f in (0, 4) Hz (as written)", AS_WRITTEN),
                             ("f = 4 Hz (fixed-frequency reading)", FIXED)):
        trials = [scenario(skeleton, motion, seed, frequency) for seed in seeds]
        for name, method in METHODS.items():
            d = 1e3 * np.array([t[name] for t in trials])
            means = d.mean(axis=1)
            print(f"| {label} | {method} | {d.mean():.1f} | {np.median(d):.1f} | "
                  f"{np.percentile(d, 95):.1f} | {d.max():.1f} | "
                  f"{means.min():.1f}–{means.max():.1f} |")


def frequency_sweep(skeleton: Skeleton, motion: Motion, seeds: range) -> None:
    """Mean distance against the artefact's frequency: one f, and f in (f_low, 4) Hz."""
    methods = ("trial_model", "per_frame", "rab2002")
    header = " | ".join(METHODS[m] for m in methods)
    for title, bands in (
            ("every component at one frequency f", [(f, f) for f in
                                                    (0.05, 0.1, 0.2, 0.33, 0.5, 1.0, 2.0, 4.0)]),
            ("f uniform in (f_low, 4) Hz", [(f, 4.0) for f in (0.0, 0.1, 0.2, 0.33, 0.5, 1.0,
                                                               2.0)])):
        print(f"\n## {title}, seeds {seeds[0]}..{seeds[-1]}: mean / 95th percentile [mm]")
        print(f"| f [Hz] | {header} |")
        print("|---|" + "---|" * len(methods))
        for band in bands:
            trials = [scenario(skeleton, motion, seed, band, methods) for seed in seeds]
            cells = []
            for name in methods:
                d = 1e3 * np.array([t[name] for t in trials])
                cells.append(f"{d.mean():.1f} / {np.percentile(d, 95):.1f}")
            label = f"{band[0]:g}" if band[0] == band[1] else f"({band[0]:g}, {band[1]:g})"
            print(f"| {label} | " + " | ".join(cells) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--sweep-trials", type=int, default=5,
                        help="seeds of the frequency sweeps (0: skip them)")
    args = parser.parse_args()
    skeleton = Skeleton(load_model())
    motion = flexion(skeleton)
    truth = landmark_trajectories(skeleton, motion, ("GH", "EM", "EL"))
    gh, em = truth.marker("GH"), truth.marker("EM")
    spread = np.linalg.svd(em - em.mean(axis=0), compute_uv=False) / np.sqrt(em.shape[0])
    centre, _ = sphere_fit(truth.positions[:, 1:])
    print(f"GH moves up to {1e3 * np.linalg.norm(gh - gh[0], axis=1).max():.1f} mm in the "
          "thorax during the flexion (the functional centre assumes 0); EM's RMS spread along "
          "its principal axes: " + " × ".join(f"{1e3 * v:.1f}" for v in spread) + " mm; the "
          f"sphere fit without artefact is {1e3 * np.linalg.norm(gh - centre, axis=1).mean():.0f}"
          " mm from GH on average")
    if args.trials:
        distribution_table(skeleton, motion, range(args.trials))
    if args.sweep_trials:
        frequency_sweep(skeleton, motion, range(args.sweep_trials))


if __name__ == "__main__":
    main()
