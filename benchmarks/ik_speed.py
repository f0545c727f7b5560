"""Speed of the multi-segment optimisation (Eq 4.6) on one core: frames per second.

1000 frames of the scapular-abduction preset (10 s at 100 Hz, 10 → 150° elevation, so GH is
away from its Z-Y-Z singularity), the 10 IK landmarks as targets: noise-free, then with 2 mm
Gaussian noise per coordinate (seeded). sc_axial_rotation is prescribed from the motion.
Sensitivity (Eq 4.8–4.9) is timed on the noisy run.

Run: python benchmarks/ik_speed.py   (threads are pinned to one core before numpy loads)
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import time  # noqa: E402

import numpy as np  # noqa: E402

from shoulder_mj.kinematics.multisegment_ik import IK_LANDMARKS, MultiSegmentIK  # noqa: E402
from shoulder_mj.kinematics.motion import landmark_trajectories  # noqa: E402
from shoulder_mj.model.definition import load_model  # noqa: E402
from shoulder_mj.kinematics.rhythm import preset_motion  # noqa: E402
from shoulder_mj.model.skeleton import Skeleton  # noqa: E402

FRAMES = 1000


def main() -> None:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    skeleton = Skeleton(load_model())
    motion = preset_motion("scapular-abduction", 10.0, FRAMES, skeleton=skeleton,
                           start_elevation=np.radians(10.0))
    truth = landmark_trajectories(skeleton, motion, IK_LANDMARKS).positions
    ik = MultiSegmentIK(skeleton, IK_LANDMARKS)
    held = motion.q[:, :1]
    rng = np.random.default_rng(0)
    print("| targets | frames | time [s] | frames/s | iterations/frame | RMS error [deg] |")
    print("|---|---|---|---|---|---|")
    for label, targets in (("noise-free", truth),
                           ("2 mm noise", truth + rng.normal(0.0, 0.002, truth.shape))):
        start = time.perf_counter()
        result = ik.solve(motion.time, targets, prescribed_values=held, start=motion.q[0])
        elapsed = time.perf_counter() - start
        error = np.degrees(np.sqrt(np.mean((result.q - motion.q) ** 2)))
        print(f"| {label} | {FRAMES} | {elapsed:.2f} | {FRAMES / elapsed:.0f} | "
              f"{result.iterations.mean():.1f} | {error:.3g} |")
    start = time.perf_counter()
    ik.bands(result, targets, 0.002)
    elapsed = time.perf_counter() - start
    print(f"\nsensitivity bands (Eq 4.8-4.9): {elapsed:.2f} s for {FRAMES} frames "
          f"({FRAMES / elapsed:.0f} frames/s)")


if __name__ == "__main__":
    main()
