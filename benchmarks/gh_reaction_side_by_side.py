"""The GH reaction side by side (issue 25): OpenSim 4.6 Static Optimization + JointReaction on our
exported .osim and on the Seth et al. 2019 thoracoscapular model (TSM) posed on the same
landmarks, beside our SLS (strength at length, the default; and constant, Eq 2.12 as printed)
and EALS (synthetic EMG), at humerothoracic 20/60/90/120/150° of the scapular-abduction preset,
unloaded, elbow extended, quasi-static (the TSM's SO fails with the preset's accelerations,
TOOLCHAIN.md).

    python benchmarks/gh_reaction_side_by_side.py    # about 5 min; writes the .txt and .json

The OpenSim part runs in the OpenSim venv (benchmarks/gh_reaction_opensim.py; --opensim-python,
default /work/venvs/opensim/bin/python; it needs scipy: --opensim-pythonpath DIR).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
from moment_arms_report import AnatomicalArms  # noqa: E402
from opensim_crosscheck import write_motion_for_opensim  # noqa: E402
from validation import SHARED  # noqa: E402

from shoulder_mj.dynamics.loadsharing import (LoadSharing, emg_tendon_forces,  # noqa: E402
                                              string_lengths)
from shoulder_mj.export import MJCF_FILE, OSIM_FILE, export_model  # noqa: E402
from shoulder_mj.kinematics.rhythm import preset_motion  # noqa: E402
from shoulder_mj.model.definition import load_model  # noqa: E402
from shoulder_mj.model.muscle_paths import MusclePaths  # noqa: E402
from shoulder_mj.model.skeleton import Skeleton  # noqa: E402
from shoulder_mj.workflows.synthetic_emg import synthetic_excitations  # noqa: E402

ELEVATIONS_DEG = (20, 60, 90, 120, 150)
OURS_GH_JOINT = "scapula_humerus_gh_elevation_link"  # the GH link whose child is the humerus
OURS_LOCKED = ("elbow_flexion", "forearm_pronation")  # as the TSM's forearm (elbow on its stop)
TSM = SHARED / "reference" / "opensim" / "ThoracoscapularShoulderModel.osim"


def ours(model, paths, skeleton, motion) -> dict[str, np.ndarray]:
    """JRF [N] of our SLS (both strengths) and EALS along `motion`."""
    args = (motion.time, motion.q, motion.qdot, motion.qddot)
    out = {}
    for strength in ("force-length", "constant"):
        out[f"SLS ({strength})"] = LoadSharing(model, paths, skeleton, strength=strength).sls(
            *args, strict=False)
    sls = out["SLS (force-length)"]
    lengths = string_lengths(paths, motion.q)
    excitation = synthetic_excitations(sls, model, lengths, seed=1)
    u = {g: excitation.column(g) for g in excitation.columns[1:] if not g.endswith("_std")}
    tendon = emg_tendon_forces(model, motion.time, paths.string_names, lengths, u)
    out["EALS (synthetic EMG, force-length)"] = LoadSharing(model, paths, skeleton).eals(
        *args, tendon, strict=False)
    return {label: r.jrf for label, r in out.items()} | {"elevation": sls.elevation}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--opensim-python", default="/work/venvs/opensim/bin/python")
    parser.add_argument("--opensim-pythonpath", default="",
                        help="PYTHONPATH for the OpenSim venv only (e.g. where scipy is)")
    parser.add_argument("--tsm", type=Path, default=TSM)
    args = parser.parse_args()
    warnings.simplefilter("ignore", RuntimeWarning)
    model = load_model()
    skeleton = Skeleton(model)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        files = export_model(model, folder, formats=("mjcf", "osim"))
        paths = MusclePaths.from_file(files[MJCF_FILE])
        motion = preset_motion("scapular-abduction", skeleton=skeleton)
        still = dataclasses.replace(motion, qdot=0 * motion.qdot, qddot=0 * motion.qddot)
        results = ours(model, paths, skeleton, still)
        elevation = np.degrees(results.pop("elevation"))
        frames = [int(np.argmin(np.abs(elevation - a))) for a in ELEVATIONS_DEG]
        arms = AnatomicalArms(paths)
        motions = []
        for k, i in enumerate(frames):
            path = folder / f"ours_{k}.mot"
            q = np.repeat(motion.q[i:i + 1], 11, axis=0)
            write_motion_for_opensim(path, SimpleNamespace(time=np.linspace(0, 1, 11), q=q),
                                     model)
            motions.append(str(path))
        request = {"ours_osim": str(files[OSIM_FILE]), "ours_gh_joint": OURS_GH_JOINT,
                   "ours_locked": list(OURS_LOCKED), "ours_motions": motions,
                   "tsm_osim": str(args.tsm),
                   "postures": [arms.posture(motion.q[i]) for i in frames]}
        (folder / "request.json").write_text(json.dumps(request))
        environment = {**os.environ, "PYTHONPATH": args.opensim_pythonpath}
        subprocess.run([args.opensim_python, str(HERE / "gh_reaction_opensim.py"),
                        str(folder / "request.json"), str(folder / "opensim.json")], check=True,
                       capture_output=True, env=environment)
        opensim = json.loads((folder / "opensim.json").read_text())
    columns = {"OpenSim SO + JR, our .osim": [r["jrf_n"] for r in opensim["ours"]],
               "OpenSim SO + JR, TSM": [r["jrf_n"] for r in opensim["tsm"]],
               **{f"shoulder_mj {label}": [float(jrf[i]) for i in frames]
                  for label, jrf in results.items()}}
    body_weight = 9.81 * float(model.subject["weight_kg"])
    lines = ["GH reaction [N] (% BW), unloaded scapular abduction, elbow extended, quasi-static, "
             "at the preset's frames nearest humerothoracic "
             + "/".join(f"{elevation[i]:.1f}" for i in frames) + "°",
             f"TSM posed on our landmarks: worst residual {max(opensim['tsm_pose_residual']):.1e}",
             "", "| | " + " | ".join(f"{a}°" for a in ELEVATIONS_DEG) + " |",
             "|---|" + "---|" * len(ELEVATIONS_DEG)]
    lines += [f"| {label} | " + " | ".join(f"{v:.0f} ({100 * v / body_weight:.0f} %)"
                                           for v in values) + " |"
              for label, values in columns.items()]
    text = "\n".join(lines) + "\n"
    (HERE / "gh_reaction_side_by_side.txt").write_text(text)
    (HERE / "gh_reaction_side_by_side.json").write_text(json.dumps(
        {"elevations_deg": [float(elevation[i]) for i in frames], "columns": columns,
         "tsm_so": columns["OpenSim SO + JR, TSM"]}, indent=1) + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
