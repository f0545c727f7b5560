"""The .osim export in OpenSim 4.6 against shoulder_mj (issue 14): landmarks, musculotendon
lengths, moment arms and gravity torques over the three standard motions; OpenSim's Static
Optimization + JointReaction against our SLS on the scapular-plane abduction; the time of each.

Needs OpenSim in the same environment as shoulder_mj (its own venv):

    python -m venv /tmp/osim && /tmp/osim/bin/pip install -e '.[opensim]'
    /tmp/osim/bin/python benchmarks/opensim_crosscheck.py   # writes opensim_crosscheck.txt
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from shoulder_mj.export import MJCF_FILE, OSIM_FILE, export_model
from shoulder_mj.export.osim import glider_coordinates
from shoulder_mj.dynamics.loadsharing import LoadSharing
from shoulder_mj.model.definition import load_model
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.names import COORDINATES
from shoulder_mj.export.opensim_check import compare_with_opensim
from shoulder_mj.kinematics.rhythm import PRESETS, preset_motion
from shoulder_mj.model.skeleton import Skeleton

OUT = Path(__file__).with_name("opensim_crosscheck.txt")
SAMPLES, DURATION = 31, 3.0
ELEVATIONS_DEG = (20, 60, 90, 120, 150)
LENGTH_BOUND, MOMENT_ARM_BOUND = 0.5e-3, 1e-3  # [m], issue 14


def write_motion_for_opensim(path: Path, motion, model) -> None:
    """The 11 coordinates and the .osim's glider coordinates [deg] of a motion on the ribcage,
    so the file meets OpenSim's constraints (OpenSim differentiates it itself)."""
    gliders = glider_coordinates(model, motion.q)
    names = [*COORDINATES, *gliders]
    q = np.column_stack([motion.q, *gliders.values()])
    rows = "\n".join(f"{t:.6f}\t" + "\t".join(f"{v:.10f}" for v in row)
                     for t, row in zip(motion.time, np.degrees(q)))
    path.write_text(f"motion\nversion=1\nnRows={len(q)}\nnColumns={len(names) + 1}\n"
                    f"inDegrees=yes\nendheader\ntime\t" + "\t".join(names) + f"\n{rows}\n")


def analyze_tool(osim_path: Path, motion_path: Path, results: Path, name: str,
                 analyses: str) -> None:
    import opensim

    setup = results / f"{name}_setup.xml"
    setup.write_text(f"""<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000"><AnalyzeTool name="{name}">
<model_file>{osim_path}</model_file><replace_force_set>false</replace_force_set>
<results_directory>{results}</results_directory><initial_time>0</initial_time>
<final_time>{DURATION}</final_time>
<solve_for_equilibrium_for_auxiliary_states>false</solve_for_equilibrium_for_auxiliary_states>
<AnalysisSet name="Analyses"><objects>{analyses}</objects></AnalysisSet>
<coordinates_file>{motion_path}</coordinates_file>
<lowpass_cutoff_frequency_for_coordinates>-1</lowpass_cutoff_frequency_for_coordinates>
</AnalyzeTool></OpenSimDocument>""")
    opensim.AnalyzeTool(str(setup)).run()


def static_optimization(osim_path: Path, motion_path: Path, results: Path):
    """OpenSim SO (Σ activation², muscle physiology) then JointReaction on the GH joint with the
    SO forces; returns (seconds, SO forces table, GH reaction on the humerus [N], ground)."""
    import opensim

    window = f"<start_time>0</start_time><end_time>{DURATION}</end_time>"
    start = time.perf_counter()
    analyze_tool(osim_path, motion_path, results, "so", f"""
<StaticOptimization name="StaticOptimization"><on>true</on>{window}
<step_interval>1</step_interval><in_degrees>true</in_degrees>
<use_model_force_set>true</use_model_force_set><activation_exponent>2</activation_exponent>
<use_muscle_physiology>true</use_muscle_physiology>
<optimizer_convergence_criterion>0.0001</optimizer_convergence_criterion>
<optimizer_max_iterations>100</optimizer_max_iterations></StaticOptimization>""")
    seconds = time.perf_counter() - start
    analyze_tool(osim_path, motion_path, results, "jr", f"""<JointReaction name="JointReaction">
<on>true</on>{window}<step_interval>1</step_interval><in_degrees>true</in_degrees>
<forces_file>{results / 'so_StaticOptimization_force.sto'}</forces_file>
<joint_names>scapula_humerus_gh_elevation_link</joint_names>
<apply_on_bodies>child</apply_on_bodies><express_in_frame>ground</express_in_frame>
</JointReaction>""")
    forces = opensim.TimeSeriesTable(str(results / "so_StaticOptimization_force.sto"))
    reaction = opensim.TimeSeriesTable(str(results / "jr_JointReaction_ReactionLoads.sto"))
    jrf = np.array([[reaction.getRowAtIndex(i)[k] for k in range(3)]
                    for i in range(reaction.getNumRows())])
    return seconds, forces, jrf


def at_elevations(elevation: np.ndarray, values: np.ndarray) -> list[float]:
    """Values at ELEVATIONS_DEG by linear interpolation in humerothoracic elevation."""
    return [float(np.interp(np.radians(e), elevation, values)) for e in ELEVATIONS_DEG]


def main() -> int:
    model = load_model()
    lines = ["# .osim export vs shoulder_mj (python benchmarks/opensim_crosscheck.py)", ""]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        start = time.perf_counter()
        files = export_model(model, folder, formats=("mjcf", "osim"))
        lines += [f"export: {time.perf_counter() - start:.1f} s (scapulothoracic constraints "
                  "exact: TS and AI on gliders)", ""]
        skeleton = Skeleton(model)
        postures = np.vstack([preset_motion(name, samples=SAMPLES, skeleton=skeleton).q
                              for name in PRESETS])
        agreement = compare_with_opensim(model, files[OSIM_FILE], files[MJCF_FILE], postures)
        lines += [f"{agreement.postures} postures (3 standard motions x {SAMPLES}):",
                  f"  markers (21) max {agreement.marker * 1e3:.2e} mm",
                  f"  gravity torques max {agreement.gravity_torque:.2e} N m",
                  f"  musculotendon length max {agreement.length * 1e3:.2f} mm, moment arm "
                  f"max {agreement.moment_arm * 1e3:.2f} mm", ""]
        beyond = agreement.beyond(LENGTH_BOUND, MOMENT_ARM_BOUND)
        lines += [f"strings within {LENGTH_BOUND * 1e3:.1f} mm length and "
                  f"{MOMENT_ARM_BOUND * 1e3:.0f} mm moment arm: "
                  f"{len(agreement.per_string) - len(beyond)}/{len(agreement.per_string)}",
                  "beyond (max length | max moment-arm difference, mm):"]
        lines += [f"  {n}: {length * 1e3:.2f} | {arm * 1e3:.2f}"
                  for n, (length, arm) in beyond.items()]
        lines.append("")

        motion = preset_motion("scapular-abduction", duration=DURATION, samples=SAMPLES,
                               skeleton=skeleton)
        motion_path = folder / "abduction.mot"
        write_motion_for_opensim(motion_path, motion, model)
        seconds_osim, _, jrf_osim = static_optimization(files[OSIM_FILE], motion_path, folder)
        paths = MusclePaths.from_file(files[MJCF_FILE])
        ours = {}
        for label, stability in (("SLS with cone", True), ("SLS without cone", False)):
            sharing = LoadSharing(model, paths, skeleton, stability=stability)
            start = time.perf_counter()
            result = sharing.sls(motion.time, motion.q, motion.qdot, motion.qddot, strict=False)
            ours[label] = (time.perf_counter() - start, result)
        elevation = ours["SLS with cone"][1].elevation
        header = "GH reaction [N] at humerothoracic " + "/".join(map(str, ELEVATIONS_DEG)) + "°"
        lines += [f"scapular abduction, {SAMPLES} frames in {DURATION} s, no load. {header}:"]
        lines.append("  OpenSim SO + JointReaction: " + " / ".join(
            f"{v:.0f}" for v in at_elevations(elevation, np.linalg.norm(jrf_osim, axis=1))))
        for label, (_, result) in ours.items():
            lines.append(f"  shoulder_mj {label}: " + " / ".join(
                f"{v:.0f}" for v in at_elevations(elevation, np.linalg.norm(
                    result.joint_reaction, axis=1))))
        lines += ["", "time per frame (same run, same machine load):",
                  f"  OpenSim SO: {1e3 * seconds_osim / SAMPLES:.1f} ms/frame"]
        for label, (seconds, _) in ours.items():
            lines.append(f"  shoulder_mj {label}: {1e3 * seconds / SAMPLES:.2f} ms/frame "
                         f"(OpenSim / ours = {seconds_osim / seconds:.0f}x)")
    OUT.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
