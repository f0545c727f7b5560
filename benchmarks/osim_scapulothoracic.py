"""The .osim's scapulothoracic constraints where our IK puts the scapula (issue 27): |Φ_TS|, |Φ_AI|
(SPEC Eq 2.10) of each subject's exported .osim at the postures `shoulder-mj ik --scale auto`
reaches on the 12 real trials of Seth et al. 2019 (CC BY 4.0: Seth A, Dong M, Matias R, Delp S
(2019) Front. Neurorobot. 13:90; via Belli et al. 2023, PLoS ONE 18(11): e0295003).

Per trial: the subject the IK fitted (`<trial>_subject.toml`), the .osim written for it and
loaded in OpenSim 4.6; at every IK frame the nine independent coordinates are set to the IK's and
locked, OpenSim assembles the model (from the previous frame's state: ac_tilt, ac_protraction and
the gliders' coordinates are free), and Φ is the subject's ribcage level at OpenSim's TS and AI
markers, and with our own model (Pinocchio) at OpenSim's 11 coordinates; beside it the largest
difference of OpenSim's dependent pair from the IK's. Run the IK first, then (OpenSim venv,
worktree first on the path):

    for t in /work/shared/data/seth2019/markers/*.trc; do shoulder-mj ik $t --scale auto \\
        --mapping examples/marker_sets/seth2019.toml --out IK/$(basename $t .trc).mot; done
    PYTHONPATH=$PWD /work/venvs/opensim/bin/python benchmarks/osim_scapulothoracic.py IK
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from shoulder_mj.export.opensim_check import assemble_on_ribcage
from shoulder_mj.export.osim import GLIDED_LANDMARKS, osim_string
from shoulder_mj.io.storage import read_storage
from shoulder_mj.kinematics.motion import DEPENDENT
from shoulder_mj.kinematics.scaling import scale_model
from shoulder_mj.model.definition import load_model
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.model.subject import read_subject
from shoulder_mj.names import COORDINATES

OUT = Path(__file__).with_name("osim_scapulothoracic.txt")
TARGET = 1e-3  # |Φ|, issue 27


def opensim_assembled(osim_text: str, q: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """OpenSim's TS and AI (n, 2, 3) [m], its 11 coordinates (n, 11) and the gliders'
    latitudes (n, 2) [rad] after assembling with the INDEPENDENT coordinates locked at q
    (n, 11) [rad], frame after frame."""
    import opensim

    with tempfile.NamedTemporaryFile("w", suffix=".osim", delete=False) as handle:
        handle.write(osim_text)
    omodel = opensim.Model(handle.name)
    state = omodel.initSystem()
    os.unlink(handle.name)
    latitudes = [omodel.getCoordinateSet().get(f"{code}_glider_latitude")
                 for code in GLIDED_LANDMARKS]
    points, assembled, latitude = np.empty((len(q), 2, 3)), np.empty_like(q), np.empty((len(q), 2))
    for k, posture in enumerate(q):
        assembled[k], points[k] = assemble_on_ribcage(omodel, state, posture)
        latitude[k] = [c.getValue(state) for c in latitudes]
    return points, assembled, latitude


def main(folder: Path) -> int:
    generic = load_model()
    lines = ["# |Phi| of each subject's .osim at its IK postures (issue 27)",
             "# PYTHONPATH=$PWD /work/venvs/opensim/bin/python benchmarks/osim_scapulothoracic.py "
             "IK_FOLDER", f"# load average {os.getloadavg()[0]:.1f}", "",
             "| trial | frames | IK max abs Phi | export CPU | .osim in OpenSim: max abs Phi_TS, "
             "Phi_AI | ours at OpenSim's coordinates: max abs Phi | OpenSim - IK dependent "
             f"pair [deg] | gliders' max abs latitude [deg] | frames above {TARGET:.0e} |",
             "|---|---|---|---|---|---|---|---|---|"]
    worst = 0.0
    for mot in sorted(folder.glob(os.environ.get("TRIALS", "*.mot"))):
        subject = folder / f"{mot.stem}_subject.toml"
        model = scale_model(generic, read_subject(subject, generic))
        skeleton = Skeleton(model)
        storage = read_storage(mot)
        q = np.column_stack([storage.column(name) for name in COORDINATES])
        ik_level = max(np.abs(skeleton.constraints(p)).max() for p in q)
        start = time.process_time()
        text = osim_string(model, model.string_counts())
        seconds = time.process_time() - start
        points, assembled, latitude = opensim_assembled(text, q)
        levels = np.abs(np.column_stack([model.ribcage_ts.level(points[:, 0]),
                                         model.ribcage_ai.level(points[:, 1])]))
        ours = np.array([np.abs(skeleton.constraints(p)).max() for p in assembled])
        dependent = [COORDINATES.index(c) for c in DEPENDENT]
        moved = np.degrees(np.abs(assembled[:, dependent] - q[:, dependent]).max())
        worst = max(worst, float(levels.max()), float(ours.max()))
        above = int(((levels.max(axis=1) > TARGET) | (ours > TARGET)).sum())
        lines.append(f"| {mot.stem} | {len(q)} | {ik_level:.1e} | {seconds:.1f} s | "
                     f"{levels[:, 0].max():.1e}, {levels[:, 1].max():.1e} | {ours.max():.1e} | "
                     f"{moved:.1e} | {np.degrees(np.abs(latitude).max()):.0f} | {above} |")
        print(lines[-1], flush=True)
    lines += ["", f"largest |Phi| over all trials: {worst:.2e} (target {TARGET:.0e})"]
    OUT.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1])))
