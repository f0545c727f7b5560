"""Normalised fibre lengths l̃_M of the shoulder-girdle muscles on real trials, ours beside the
TSM's (issue 24's diagnosis: which muscles make SLS infeasible). Ours: the subject and motion
`ik --scale auto` wrote (benchmarks/real_subject.py's --work cache), l̃_M = (l_MT - l_TS) / l_M0
with the tendon at slack length, as SLS's strength (dynamics/loadsharing.py). The TSM's: the
authors' subject-scaled TSM posed by their own IK of the same trial (OpenSim 4.6, run in the
interpreter given by --opensim), the same formula with its parameters. Our groups take their
l_M0 and l_TS from these TSM muscles (shoulder_mj/data/generic_model.toml, parameter_source),
mapped by the ratio of rest path lengths.

Data: ../shared/data/seth2019 (CC BY 4.0). Seth A, Dong M, Matias R, Delp S (2019) Front.
Neurorobot. 13:90; Belli I et al. (2023) PLoS ONE 18(11): e0295003.

    OPENBLAS_NUM_THREADS=1 python benchmarks/real_subject_fibres.py \
        --opensim /work/venvs/opensim/bin/python [--work /tmp/shoulder_mj_real_subject] [TRIAL ...]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

OURS_TO_TSM = {
    "levator_scapulae": "LevatorScapulae", "rhomboid_minor": "Rhomboideus_S",
    "rhomboid_major_t1_t2": "Rhomboideus_I", "trapezius_c1_c6": "TrapeziusClavicle_S",
    "trapezius_c7": "TrapeziusScapula_S", "trapezius_t1": "TrapeziusScapula_M",
    "trapezius_t2_t7": "TrapeziusScapula_I", "serratus_anterior_middle": "SerratusAnterior_M",
    "serratus_anterior_lower": "SerratusAnterior_I", "pectoralis_minor": "PectoralisMinor",
    "deltoid_acromial": "DeltoideusScapula_M",
}
STEP = 5  # every 5th frame


def tsm_fibres(trial: str, data: Path) -> dict[str, list[float]]:
    """In the opensim interpreter: l̃_M of the TSM muscles along the authors' IK of the trial."""
    import opensim

    opensim.Logger.setLevelString("error")
    weight = "2kgWeight" if trial[-2] == "2" else "noWeight"
    model = opensim.Model(str(data / "models" / f"TSM_subject_{weight}.osim"))
    state = model.initSystem()
    table = opensim.TimeSeriesTable(str(data / "ik_opensim" / f"{trial}.mot"))
    labels = table.getColumnLabels()
    matrix = table.getMatrix()  # to_numpy of the temporary alone crashes (double free)
    values = np.array(matrix.to_numpy())
    coordinates = model.getCoordinateSet()
    muscles = {n: model.getMuscles().get(n) for n in OURS_TO_TSM.values()}
    out: dict[str, list[float]] = {n: [] for n in muscles}
    for row in values[::STEP]:
        for label, value in zip(labels, row):
            c = coordinates.get(label)
            c.setValue(state, np.radians(value) if c.getMotionType() == 1 else value, False)
        model.assemble(state)
        model.realizePosition(state)
        for name, m in muscles.items():
            out[name].append((m.getLength(state) - m.getTendonSlackLength())
                             / m.getOptimalFiberLength())
    return out


def our_fibres(trial: str, work: Path) -> dict[str, np.ndarray]:
    """l̃_M of our groups (mean over their strings) along the motion ik wrote."""
    from real_subject import subject_motion

    from shoulder_mj.dynamics.loadsharing import group_of, string_lengths
    from shoulder_mj.workflows.analysis import muscle_paths

    model, motion, _ = subject_motion(trial, work)
    paths = muscle_paths(model)
    lengths = string_lengths(paths, motion.q[::STEP])
    owner = np.array([group_of(n) for n in paths.string_names])
    return {g: (lengths[:, owner == g].mean(axis=1) - model.muscles[g].tendon_slack_length)
            / model.muscles[g].optimal_fiber_length for g in OURS_TO_TSM}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("trials", nargs="*", default=["ABD22", "FLX23", "SHRUG02", "SHRUG22"])
    parser.add_argument("--work", type=Path, default=Path("/tmp/shoulder_mj_real_subject"))
    parser.add_argument("--data", type=Path, help="the data set (default: real_subject.py's)")
    parser.add_argument("--opensim", help="python interpreter with opensim 4.6")
    parser.add_argument("--tsm", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.tsm:
        print(json.dumps(tsm_fibres(args.tsm, args.data)))
        return 0
    sys.path.insert(0, str(Path(__file__).parent))
    from real_subject import DATA

    data = args.data or DATA
    print("| trial | muscle (ours / TSM) | l̃_M ours: first frame, min-max | TSM: first frame, "
          "min-max |\n|---|---|---|---|")
    for trial in args.trials:
        tsm = json.loads(subprocess.run(
            [args.opensim, __file__, "--tsm", trial, "--data", str(data)], check=True,
            capture_output=True, text=True).stdout.splitlines()[-1])
        for group, fibre in our_fibres(trial, args.work).items():
            other = np.array(tsm[OURS_TO_TSM[group]])
            print(f"| {trial} | {group} / {OURS_TO_TSM[group]} | {fibre[0]:.2f}, "
                  f"{fibre.min():.2f}-{fibre.max():.2f} | {other[0]:.2f}, "
                  f"{other.min():.2f}-{other.max():.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
