"""OpenSim 4.6 Static Optimization + JointReaction at quasi-static postures, on our exported .osim
and on the Seth et al. 2019 thoracoscapular model (TSM) posed on the same landmarks (issue 25).

Runs in the OpenSim venv; called by benchmarks/gh_reaction_side_by_side.py, which writes the
input JSON (our .osim, a .mot per posture, the landmarks of each posture) and reads the output.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np
import opensim as osim

sys.path.insert(0, str(Path(__file__).parent))
from moment_arms_tsm import GH, Tsm  # noqa: E402

TSM_GH_JOINT = "GlenoHumeral"
# held: the thorax (no muscle balances it) and the forearm (no forearm muscles), as in its IK
TSM_LOCKED = ("ground_thorax_rot_x", "ground_thorax_rot_y", "ground_thorax_rot_z",
              "elbow_flexion", "pro_sup")


def analyze(model_path: Path, motion: Path, folder: Path, name: str, analyses: str) -> None:
    setup = folder / f"{name}_setup.xml"
    setup.write_text(f"""<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000"><AnalyzeTool name="{name}">
<model_file>{model_path}</model_file><replace_force_set>false</replace_force_set>
<results_directory>{folder}</results_directory><initial_time>0</initial_time>
<final_time>1</final_time>
<solve_for_equilibrium_for_auxiliary_states>false</solve_for_equilibrium_for_auxiliary_states>
<AnalysisSet name="Analyses"><objects>{analyses}</objects></AnalysisSet>
<coordinates_file>{motion}</coordinates_file>
<lowpass_cutoff_frequency_for_coordinates>-1</lowpass_cutoff_frequency_for_coordinates>
</AnalyzeTool></OpenSimDocument>""")
    osim.AnalyzeTool(str(setup)).run()


def gh_reaction(model_path: Path, motion: Path, joint: str, folder: Path) -> dict:
    """SO (Σ activation², muscle physiology) then JointReaction with SO's forces (TOOLCHAIN:
    JointReaction needs the force file); the GH force on the humerus [N] at t = 0.5 s."""
    window = "<start_time>0.5</start_time><end_time>0.5</end_time>"
    analyze(model_path, motion, folder, "so", f"""
<StaticOptimization name="StaticOptimization"><on>true</on>{window}
<step_interval>1</step_interval><in_degrees>true</in_degrees>
<use_model_force_set>true</use_model_force_set><activation_exponent>2</activation_exponent>
<use_muscle_physiology>true</use_muscle_physiology>
<optimizer_convergence_criterion>0.0001</optimizer_convergence_criterion>
<optimizer_max_iterations>200</optimizer_max_iterations></StaticOptimization>""")
    analyze(model_path, motion, folder, "jr", f"""<JointReaction name="JointReaction">
<on>true</on>{window}<step_interval>1</step_interval><in_degrees>true</in_degrees>
<forces_file>{folder / 'so_StaticOptimization_force.sto'}</forces_file>
<joint_names>{joint}</joint_names>
<apply_on_bodies>child</apply_on_bodies><express_in_frame>ground</express_in_frame>
</JointReaction>""")
    reaction = osim.TimeSeriesTable(str(folder / "jr_JointReaction_ReactionLoads.sto"))
    row = reaction.getRowAtIndex(reaction.getNumRows() - 1)
    forces = osim.TimeSeriesTable(str(folder / "so_StaticOptimization_force.sto"))
    labels = forces.getColumnLabels()
    frow = forces.getRowAtIndex(forces.getNumRows() - 1)
    return {"jrf_n": float(np.linalg.norm([row[k] for k in range(3)])),
            "forces_n": {labels[k]: float(frow[k]) for k in range(len(labels))}}


def constant_motion(path: Path, names: list[str], degrees: list[float]) -> None:
    times = np.linspace(0.0, 1.0, 11)  # the spline OpenSim fits needs ≥ 6 rows
    rows = "\n".join(f"{t:.3f}\t" + "\t".join(f"{v:.10f}" for v in degrees) for t in times)
    path.write_text(f"motion\nversion=1\nnRows={times.size}\nnColumns={len(names) + 1}\n"
                    "inDegrees=yes\nendheader\ntime\t" + "\t".join(names) + f"\n{rows}\n")


def locked_copy(path: str, locked: tuple[str, ...], unclamped: tuple[str, ...],
                out: Path) -> Path:
    """The model with coordinates `locked` (SO leaves them out) and `unclamped`."""
    model = osim.Model(path)
    for name in locked:
        model.getCoordinateSet().get(name).set_locked(True)
    for name in unclamped:
        model.getCoordinateSet().get(name).set_clamped(False)
    model.printToXML(str(out))
    return out


def tsm_motions(tsm_path: str, postures: list[dict], folder: Path
                ) -> tuple[Path, list[Path], list[float]]:
    """The TSM with thorax and forearm locked, its GH unclamped (our postures reach axial_rot
    beyond its ±90°, moment_arms_tsm.py), a constant .mot per posture (our landmarks) and the
    posing residuals."""
    tsm = Tsm(tsm_path)
    locked = locked_copy(tsm_path, TSM_LOCKED, tuple(GH), folder / "tsm_locked.osim")
    names = [tsm.coords.get(i).getName() for i in range(tsm.coords.getSize())]
    motions, residuals = [], []
    for k, posture in enumerate(postures):
        residuals.append(tsm.pose({c: np.array(v) for c, v in posture.items()}))
        values = [np.degrees(tsm.coords.get(i).getValue(tsm.state))
                  if tsm.coords.get(i).getMotionType() == 1 else tsm.coords.get(i).getValue(
                      tsm.state) for i in range(tsm.coords.getSize())]
        path = folder / f"tsm_{k}.mot"
        constant_motion(path, names, values)
        motions.append(path)
    return locked, motions, residuals


def main(request_path: str, out_path: str) -> None:
    request = json.loads(Path(request_path).read_text())
    out = {"ours": [], "tsm": [], "tsm_pose_residual": []}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        ours = locked_copy(request["ours_osim"], tuple(request["ours_locked"]), (),
                           folder / "ours_locked.osim")
        for k, motion in enumerate(request["ours_motions"]):
            sub = folder / f"ours_{k}"
            sub.mkdir()
            out["ours"].append(gh_reaction(ours, Path(motion), request["ours_gh_joint"], sub))
        locked, motions, residuals = tsm_motions(request["tsm_osim"], request["postures"],
                                                 folder)
        out["tsm_pose_residual"] = residuals
        for k, motion in enumerate(motions):
            sub = folder / f"tsm_{k}"
            sub.mkdir()
            out["tsm"].append(gh_reaction(locked, motion, TSM_GH_JOINT, sub))
    Path(out_path).write_text(json.dumps(out))


if __name__ == "__main__":
    main(*sys.argv[1:3])
