"""The .osim's scapulothoracic couplers where our IK puts the scapula (issue 27): |Φ_TS|, |Φ_AI|
(SPEC Eq 2.10) of each subject's exported .osim at the postures `shoulder-mj ik --scale auto`
reaches on the 12 real trials of Seth et al. 2019 (CC BY 4.0: Seth A, Dong M, Matias R, Delp S
(2019) Front. Neurorobot. 13:90; via Belli et al. 2023, PLoS ONE 18(11): e0295003).

Per trial: the subject the IK fitted (`<trial>_subject.toml`), its coupling fit, the .osim written
with it and loaded in OpenSim 4.6; at every IK frame OpenSim's two coupler functions give the
dependent coordinates from the four independent ones, OpenSim places TS and AI, and Φ is the
subject's ribcage level there. Run the IK first, then (OpenSim venv, worktree first on the path):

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

from shoulder_mj.export.osim import coupling_fit, osim_string
from shoulder_mj.io.storage import read_storage
from shoulder_mj.kinematics.scaling import scale_model
from shoulder_mj.model.definition import ShoulderModel, load_model
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.model.subject import read_subject
from shoulder_mj.names import COORDINATES

OUT = Path(__file__).with_name("osim_scapulothoracic.txt")
TARGET = 1e-3  # |Φ|, issue 27


def opensim_levels(osim_text: str, model: ShoulderModel, q: np.ndarray) -> np.ndarray:
    """|Φ_TS|, |Φ_AI| (n, 2) with OpenSim's couplers giving the dependent coordinates and
    OpenSim placing the landmarks, the other coordinates as in q (n, 11) [rad]."""
    import opensim

    with tempfile.NamedTemporaryFile("w", suffix=".osim", delete=False) as handle:
        handle.write(osim_text)
    omodel = opensim.Model(handle.name)
    state = omodel.initSystem()
    os.unlink(handle.name)
    couplers = [opensim.CoordinateCouplerConstraint.safeDownCast(
        omodel.getConstraintSet().get(i)) for i in range(omodel.getConstraintSet().getSize())]
    coordinates = [omodel.getCoordinateSet().get(n) for n in COORDINATES]
    markers = [omodel.getMarkerSet().get(code) for code in ("TS", "AI")]
    out = np.empty((len(q), 2))
    for k, posture in enumerate(q):
        values = posture.copy()
        for coupler in couplers:
            names = coupler.getIndependentCoordinateNames()
            x = opensim.Vector([float(posture[COORDINATES.index(names.get(i))])
                                for i in range(names.getSize())])
            values[COORDINATES.index(coupler.getDependentCoordinateName())] = \
                coupler.getFunction().calcValue(x)
        for coordinate, value in zip(coordinates, values):
            coordinate.setValue(state, float(value), False)
        omodel.realizePosition(state)
        points = [np.array([m.getLocationInGround(state).get(i) for i in range(3)])
                  for m in markers]
        out[k] = np.abs([model.ribcage_ts.level(points[0]), model.ribcage_ai.level(points[1])])
    return out


def main(folder: Path) -> int:
    generic = load_model()
    lines = ["# |Phi| of each subject's .osim couplers at its IK postures (issue 27)",
             "# PYTHONPATH=$PWD /work/venvs/opensim/bin/python benchmarks/osim_scapulothoracic.py "
             "IK_FOLDER", f"# load average {os.getloadavg()[0]:.1f}", "",
             "| trial | frames | IK max abs Phi | coupling order, fit postures "
             "| fit's own max abs Phi "
             "(motions, workspace) | .osim in OpenSim: max abs Phi_TS, Phi_AI | frames above "
             f"{TARGET:.0e} |", "|---|---|---|---|---|---|---|"]
    worst = 0.0
    for mot in sorted(folder.glob(os.environ.get("TRIALS", "*.mot"))):
        subject = folder / f"{mot.stem}_subject.toml"
        model = scale_model(generic, read_subject(subject, generic))
        skeleton = Skeleton(model)
        storage = read_storage(mot)
        q = np.column_stack([storage.column(name) for name in COORDINATES])
        ik_level = max(np.abs(skeleton.constraints(p)).max() for p in q)
        start = time.process_time()
        fit = coupling_fit(model)
        seconds = time.process_time() - start
        levels = opensim_levels(osim_string(model, model.string_counts(), fit), model, q)
        worst = max(worst, float(levels.max()))
        lines.append(f"| {mot.stem} | {len(q)} | {ik_level:.1e} | {fit.order}, {fit.samples} "
                     f"({seconds:.0f} s CPU) | {fit.max_level_motions:.1e}, "
                     f"{fit.max_level_workspace:.1e} | {levels[:, 0].max():.1e}, "
                     f"{levels[:, 1].max():.1e} | {int((levels.max(axis=1) > TARGET).sum())} |")
        print(lines[-1], flush=True)
    lines += ["", f"largest |Phi| over all trials: {worst:.2e} (target {TARGET:.0e})"]
    OUT.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1])))
