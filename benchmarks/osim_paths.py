"""One path per muscle in every tool (issue 27): each string's OpenSim path (our .osim export)
against MuJoCo's (our MJCF) over the three standard motions and 20 random feasible postures: per
string the largest |Δ length| and |Δ moment arm| (about which coordinate, where), OpenSim's moment
arm from its own computeMomentArm and, beside it, from central differences of its lengths
(labelled "OpenSim excursion"), which separates a different path from a different moment-arm
computation.

Needs OpenSim in the same environment as shoulder_mj (its own venv; from a worktree put it first):

    PYTHONPATH=$PWD /work/venvs/opensim/bin/python benchmarks/osim_paths.py  # -> osim_paths.txt
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from shoulder_mj.errors import SolverError
from shoulder_mj.export import MJCF_FILE, OSIM_FILE, export_model
from shoulder_mj.export.opensim_check import load_unconstrained, string_paths
from shoulder_mj.kinematics.motion import DEPENDENT, INDEPENDENT, solve_dependent
from shoulder_mj.kinematics.rhythm import PRESETS, preset_motion
from shoulder_mj.model.definition import ShoulderModel, load_model
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.names import COORDINATES

OUT = Path(__file__).with_name("osim_paths.txt")
SAMPLES, RANDOM_POSTURES, SEED = 31, 20, 0
LENGTH_BOUND, MOMENT_ARM_BOUND = 0.5e-3, 1e-3  # [m], issue 27
STEP = 1e-6  # [rad], central differences of OpenSim's lengths


def random_feasible_postures(model: ShoulderModel, skeleton: Skeleton, motions: np.ndarray,
                             count: int, seed: int) -> np.ndarray:
    """`count` postures with the scapula on the ribcage: the four independent girdle coordinates
    uniform in the standard motions' envelope, the dependent pair solved (Newton, continued from
    the nearest motion sample) and within its ranges; GH, elbow and forearm uniform in their
    ranges."""
    rng = np.random.default_rng(seed)
    girdle = [COORDINATES.index(c) for c in INDEPENDENT[:4]]
    dependent = [COORDINATES.index(c) for c in DEPENDENT]
    arm = [i for i in range(len(COORDINATES)) if i not in girdle + dependent]
    ranges = np.array([c.range for c in model.coordinates])
    low, high = motions[:, girdle].min(axis=0), motions[:, girdle].max(axis=0)
    out = []
    while len(out) < count:
        point = rng.uniform(low, high)
        q = motions[np.argmin(np.linalg.norm(motions[:, girdle] - point, axis=1))].copy()
        start = q[girdle].copy()
        try:
            for fraction in np.linspace(0.25, 1.0, 4):
                q[girdle] = start + fraction * (point - start)
                q = solve_dependent(skeleton, q)
        except SolverError:
            continue
        if np.all((q[dependent] >= ranges[dependent, 0]) & (q[dependent] <= ranges[dependent, 1])):
            q[arm] = rng.uniform(ranges[arm, 0], ranges[arm, 1])
            out.append(q)
    return np.array(out)


def opensim_excursion_arms(omodel, state, muscles, coordinates, q: np.ndarray) -> np.ndarray:
    """-ΔL/Δq of OpenSim's lengths by central differences (11, n_strings) [m], one coordinate
    moved at a time (no assembly: it would move the coordinates free to satisfy the constraints,
    which are off)."""
    out = np.empty((len(coordinates), len(muscles)))
    for i, coordinate in enumerate(coordinates):
        lengths = []
        for sign in (1.0, -1.0):
            coordinate.setValue(state, float(q[i] + sign * STEP), False)
            omodel.realizePosition(state)
            lengths.append(np.array([m.getLength(state) for m in muscles]))
        coordinate.setValue(state, float(q[i]), False)
        omodel.realizePosition(state)
        out[i] = -(lengths[0] - lengths[1]) / (2 * STEP)
    return out


def main() -> int:
    model = load_model()
    skeleton = Skeleton(model)
    motions = {name: preset_motion(name, samples=SAMPLES, skeleton=skeleton).q
               for name in PRESETS}
    stacked = np.vstack(list(motions.values()))
    sets = dict(motions, random=random_feasible_postures(model, skeleton, stacked,
                                                         RANDOM_POSTURES, SEED))
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        files = export_model(model, Path(tmp), formats=("mjcf", "osim"))
        export_seconds = time.perf_counter() - start
        paths = MusclePaths.from_file(files[MJCF_FILE])
        omodel, state = load_unconstrained(files[OSIM_FILE])
        coordinates = [omodel.getCoordinateSet().get(name) for name in COORDINATES]
        muscles = [omodel.getMuscles().get(name) for name in paths.string_names]
        rows = []  # (set, posture, ΔL (n,), Δarm (11, n), Δarm excursion (11, n))
        for label, postures in sets.items():
            for k, q in enumerate(postures):
                for coordinate, value in zip(coordinates, q):
                    coordinate.setValue(state, float(value), False)
                omodel.realizePosition(state)
                lengths, arms = string_paths(state, muscles, coordinates)
                excursion = opensim_excursion_arms(omodel, state, muscles, coordinates, q)
                ours = paths.moment_arms(q)
                rows.append((label, k, lengths - paths.lengths(q), arms - ours,
                             excursion - ours))
    dl = np.abs(np.array([r[2] for r in rows]))  # (postures, strings)
    da = np.abs(np.array([r[3] for r in rows]))  # (postures, 11, strings)
    de = np.abs(np.array([r[4] for r in rows]))
    load = os.getloadavg()[0]
    lines = ["# OpenSim 4.6 (.osim export) vs MuJoCo (MJCF) string paths, issue 27",
             "# PYTHONPATH=$PWD /work/venvs/opensim/bin/python benchmarks/osim_paths.py",
             f"# export {export_seconds:.0f} s wall, load average {load:.1f}",
             "",
             f"postures: {', '.join(f'{n} {len(p)}' for n, p in sets.items())} (random: seed "
             f"{SEED}, girdle in the standard motions' envelope on the ribcage, GH/elbow/forearm "
             "uniform in their ranges); all 11 coordinates set alike, constraints off",
             f"bounds {LENGTH_BOUND * 1e3:.1f} mm length, {MOMENT_ARM_BOUND * 1e3:.0f} mm moment "
             "arm; moment arms: OpenSim computeMomentArm (and its excursion -dL/dq) - MuJoCo",
             "",
             "| string | max abs dL [mm] (where) | max abs d arm [mm] (coordinate, where) | "
             "OpenSim excursion: max abs d arm [mm] | within |",
             "|---|---|---|---|---|"]
    beyond = 0
    for j, name in enumerate(paths.string_names):
        kl = int(np.argmax(dl[:, j]))
        ka, ca = np.unravel_index(np.argmax(da[:, :, j]), da[:, :, j].shape)
        ok = dl[kl, j] <= LENGTH_BOUND and da[ka, ca, j] <= MOMENT_ARM_BOUND
        beyond += not ok
        lines.append(f"| {name} | {dl[kl, j] * 1e3:.3f} ({rows[kl][0]} {rows[kl][1]}) | "
                     f"{da[ka, ca, j] * 1e3:.3f} ({COORDINATES[ca]}, {rows[ka][0]} {rows[ka][1]})"
                     f" | {de[:, :, j].max() * 1e3:.3f} | {'yes' if ok else 'NO'} |")
    lines += ["", f"strings within both bounds: {len(paths.string_names) - beyond}/"
              f"{len(paths.string_names)}; largest dL {dl.max() * 1e3:.3f} mm, d arm "
              f"{da.max() * 1e3:.3f} mm (OpenSim excursion {de.max() * 1e3:.3f} mm)"]
    OUT.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
