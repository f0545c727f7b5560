"""Load-sharing speed and reference figures (issue 5; SPEC §2). Command:

    python benchmarks/loadsharing_speed.py [--frames 100] [--repeats 3]

1. Seconds per frame of SLS with the stability cone, moment arms and inverse dynamics included,
   on one core, with 1 string per muscle group (42 strings) and 10 per group (420 strings):
   targets 1 ms and 10 ms per frame. The motion is GH elevation 0 → 150° in the 30° plane in
   5 s with the girdle at rest, nothing in the hand (with 2 kg, one string per group cannot
   carry the arm near 100°: those frames are named infeasible, and cost a linear program each).
2. The GH joint reaction of that motion (default strings, 0 and 2 kg in the hand) at
   gh_elevation 20/60/90/120/150°, in N and % body weight, with the stability ratio.
3. The same for the thesis's own case, Fig 2.5: abduction in the scapular plane with the
   scapulohumeral rhythm (`rhythm.preset_motion("scapular-abduction")`, Ludewig 2009), at
   humerothoracic elevations 20/60/90/120/150°.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: BLAS threads off before numpy
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from shoulder_mj.export import MJCF_FILE, export_model  # noqa: E402
from shoulder_mj.dynamics.loadsharing import LoadSharing  # noqa: E402
from shoulder_mj.model.definition import load_model  # noqa: E402
from shoulder_mj.model.muscle_paths import MusclePaths  # noqa: E402
from shoulder_mj.names import COORDINATES  # noqa: E402
from shoulder_mj.kinematics.rhythm import preset_motion  # noqa: E402
from shoulder_mj.model.skeleton import Skeleton  # noqa: E402

ELEVATION = COORDINATES.index("gh_elevation")
THESIS_FIG_2_5 = "276 N at 20°, rising to 585 N (69.8 % BW) at 122°, then decreasing"


def elevation_motion(frames: int, stop_deg: float = 150.0, duration: float = 5.0):
    """GH elevation 0 → stop in the 30° plane, girdle at rest, quintic in time (analytic q̇, q̈)."""
    time_ = np.linspace(0.0, duration, frames)
    s = time_ / duration
    span = np.radians(stop_deg)
    q, qdot, qddot = np.zeros((frames, 11)), np.zeros((frames, 11)), np.zeros((frames, 11))
    q[:, ELEVATION] = span * (10 * s**3 - 15 * s**4 + 6 * s**5)
    qdot[:, ELEVATION] = span * (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    qddot[:, ELEVATION] = span * (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    q[:, COORDINATES.index("gh_plane_of_elevation")] = np.radians(30.0)
    return time_, q, qdot, qddot


def sharing(model, strings, folder, **options) -> LoadSharing:
    paths = MusclePaths.from_file(export_model(model, folder, strings)[MJCF_FILE])
    return LoadSharing(model, paths, **options)


def speed(model, folder: str, frames: int, repeats: int) -> None:
    motion = elevation_motion(frames)
    print(f"## Speed: SLS with the stability cone, {frames} frames, one core\n")
    print("| strings | total [ms/frame] | of which inverse dynamics, moment arms, JRF map "
          "| ProxSuite at every frame [ms/frame] | max equilibrium residual |")
    print("|---|---|---|---|---|")
    for per_group in (1, 10):
        ls = sharing(model, per_group, os.path.join(folder, f"s{per_group}"))
        direct = LoadSharing(model, ls.paths, active_set_updates=0)
        totals, assembly, every_frame = [], [], []
        for _ in range(repeats):
            start = time.perf_counter()
            ls.mechanics(*motion)
            assembly.append((time.perf_counter() - start) / frames)
            result = ls.sls(*motion)
            totals.append(result.seconds_per_frame)
            every_frame.append(direct.sls(*motion).seconds_per_frame)
        print(f"| {len(ls.string_names)} | {1e3 * min(totals):.2f} | {1e3 * min(assembly):.2f} | "
              f"{1e3 * min(every_frame):.2f} | {np.max(result.residual):.1e} |")


def jrf_row(result, angle_of_frame: np.ndarray, angles) -> list[str]:
    """JRF [N, % BW] and SR at the frames nearest each angle [deg], then the peak."""
    cells = []
    for angle in angles:
        i = int(np.argmin(np.abs(angle_of_frame - angle)))
        if result.status[i] != "solved":
            cells.append(result.status[i])
            continue
        ratio = result.stability_ratio[i]
        sr = "" if np.isnan(ratio) else f", SR {ratio:.2f}"
        cells.append(f"{result.jrf[i]:.0f} N ({100 * result.jrf[i] / result.body_weight:.0f} % BW"
                     f"{sr})")
    peak = int(np.nanargmax(result.jrf))
    cells.append(f"{result.jrf[peak]:.0f} N at {angle_of_frame[peak]:.0f}°")
    return cells


def reference_figures(model, folder: str) -> None:
    angles = (20.0, 60.0, 90.0, 120.0, 150.0)
    header = ("| hand load | stability | " + " | ".join(f"{a:.0f}°" for a in angles)
              + " | peak |\n|---|---|" + "---|" * (len(angles) + 1))
    motion = elevation_motion(151)
    print("\n## GH joint reaction, GH elevation 0 → 150° in the 30° plane, girdle at rest\n")
    print(header)
    for load in (0.0, 2.0):
        for stability in (True, False):
            ls = sharing(model, None, os.path.join(folder, "default"), hand_load_kg=load,
                         stability=stability)
            result = ls.sls(*motion, strict=False)
            cells = jrf_row(result, np.degrees(result.q[:, ELEVATION]), angles)
            print(f"| {load:g} kg | {'cone' if stability else 'off'} | " + " | ".join(cells)
                  + " |")
    print("\nAngles: gh_elevation (humerothoracic is up to 2.6° less).")
    rhythm = preset_motion("scapular-abduction", duration=5.0, samples=151,
                           skeleton=Skeleton(model))
    print("\n## GH joint reaction, scapular-plane abduction with the Ludewig rhythm (Fig 2.5)\n")
    print(f"Thesis Fig 2.5: {THESIS_FIG_2_5}.\n")
    print(header.replace("| stability |", "| elbow |", 1))
    elbow = COORDINATES.index("elbow_flexion")
    for load, flexion in ((0.0, 0.0), (2.0, 0.0), (0.0, 90.0), (2.0, 90.0)):
        q = rhythm.q.copy()
        q[:, elbow] = np.radians(flexion)  # the forearm is free of the girdle constraints
        ls = sharing(model, None, os.path.join(folder, "default"), hand_load_kg=load)
        result = ls.sls(rhythm.time, q, rhythm.qdot, rhythm.qddot, strict=False)
        cells = jrf_row(result, np.degrees(result.elevation), angles)
        print(f"| {load:g} kg | {flexion:.0f}° | " + " | ".join(cells) + " |")
    print("\nAngles: humerothoracic elevation; stability cone on.")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--skip-reference", action="store_true")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    model = load_model()
    with tempfile.TemporaryDirectory() as folder:
        speed(model, folder, args.frames, args.repeats)
        if not args.skip_reference:
            reference_figures(model, folder)


if __name__ == "__main__":
    main()
