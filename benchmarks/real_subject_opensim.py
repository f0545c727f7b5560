"""OpenSim's side of benchmarks/real_subject.py (issue 24): Static Optimization (Σ activation²,
muscle physiology) then JointReaction of the GlenoHumeral joint with SO's forces, of the
subject-scaled TSM (../shared/data/seth2019/models; the 2 kg model for the 2 kg trials) on
OpenSim's own IK of each trial, every STEP-th frame; the coordinates low-passed at 6 Hz by the
AnalyzeTool. Writes benchmarks/real_subject_opensim.txt (per frame: JRF magnitude, SO's
constraint violation, activation and force / max isometric force per EMG channel), which
real_subject.py reads. Runs in the OpenSim venv, not shoulder_mj's:

    /work/venvs/opensim/bin/python benchmarks/real_subject_opensim.py [--results DIR]
        [--trials FLX03,FLX22]  # the other trials' rows in the file are kept

Data: Seth A, Dong M, Matias R, Delp S (2019) Front. Neurorobot. 13:90 (CC BY 4.0).
"""

from __future__ import annotations

import argparse
import os
import re
import time
from pathlib import Path

import numpy as np
import opensim

DATA = next((p / "shared" / "data" / "seth2019" for p in Path(__file__).resolve().parents[2:4]
             if (p / "shared").is_dir()), Path("../shared/data/seth2019"))  # beside the repo
OUT = Path(__file__).with_name("real_subject_opensim.txt")
TRIALS = ("ABD02", "ABD03", "ABD22", "ABD23", "FLX02", "FLX03", "FLX22", "FLX23",
          "SHRUG02", "SHRUG03", "SHRUG22", "SHRUG23")
STEP = 10  # every 10th frame of 100 Hz: ~560 ms per SO frame (TOOLCHAIN.md)
# The TSM's muscles under each electrode, by the same sites as examples/emg_maps (the TSM's
# trapezius and serratus parts are the ones our model's groups take their parameters from).
CHANNELS = {
    "AD": ("DeltoideusClavicle_A",), "MD": ("DeltoideusScapula_M",),
    "PD": ("DeltoideusScapula_P",), "TS": ("TrapeziusClavicle_S", "TrapeziusScapula_S"),
    "TM": ("TrapeziusScapula_M",), "TI": ("TrapeziusScapula_I",),
    "Infra": ("Infraspinatus_S", "Infraspinatus_I"),
    "SA": ("SerratusAnterior_M", "SerratusAnterior_I"),
    "LatD": ("LatissimusDorsi_S", "LatissimusDorsi_M", "LatissimusDorsi_I"),
    "PM_Sternal": ("PectoralisMajorThorax_M", "PectoralisMajorThorax_I"),
    "PM_Clav": ("PectoralisMajorClavicle_S",), "TMajor": ("TeresMajor",),
    "Bic": ("BIC_long", "BIC_brevis"), "Tric": ("TRIlong",),
}
VIOLATION = re.compile(r"time = (\S+) Performance = \S+ Constraint violation = (\S+)")


def model_file(trial: str) -> Path:
    name = "TSM_subject_2kgWeight.osim" if trial[-2] == "2" else "TSM_subject_noWeight.osim"
    return DATA / "models" / name


def analyze(trial: str, folder: Path, name: str, analyses: str) -> None:
    mot = DATA / "ik_opensim" / f"{trial}.mot"
    times = opensim.TimeSeriesTable(str(mot)).getIndependentColumn()
    setup = folder / f"{trial}_{name}_setup.xml"
    setup.write_text(f"""<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000"><AnalyzeTool name="{trial}_{name}">
<model_file>{model_file(trial)}</model_file><replace_force_set>false</replace_force_set>
<results_directory>{folder}</results_directory><initial_time>{times[0]}</initial_time>
<final_time>{times[-1]}</final_time>
<solve_for_equilibrium_for_auxiliary_states>false</solve_for_equilibrium_for_auxiliary_states>
<AnalysisSet name="Analyses"><objects>{analyses.format(t0=times[0], t1=times[-1])}</objects>
</AnalysisSet><coordinates_file>{mot}</coordinates_file>
<lowpass_cutoff_frequency_for_coordinates>6</lowpass_cutoff_frequency_for_coordinates>
</AnalyzeTool></OpenSimDocument>""")
    opensim.AnalyzeTool(str(setup)).run()


def run(trial: str, folder: Path) -> None:
    """SO then JointReaction of one trial into folder, with OpenSim's log in folder/opensim.log
    (where collect() reads SO's constraint violations; the default sink stays in the first
    trial's folder)."""
    os.chdir(folder)
    opensim.Logger.removeFileSink()
    opensim.Logger.addFileSink(str(folder / "opensim.log"))
    window = (f"<start_time>{{t0}}</start_time><end_time>{{t1}}</end_time>"
              f"<step_interval>{STEP}</step_interval><in_degrees>true</in_degrees>")
    analyze(trial, folder, "so", f"""<StaticOptimization name="StaticOptimization"><on>true</on>
{window}<use_model_force_set>true</use_model_force_set><activation_exponent>2</activation_exponent>
<use_muscle_physiology>true</use_muscle_physiology>
<optimizer_convergence_criterion>0.0001</optimizer_convergence_criterion>
<optimizer_max_iterations>100</optimizer_max_iterations></StaticOptimization>""")
    analyze(trial, folder, "jr", f"""<JointReaction name="JointReaction"><on>true</on>{window}
<forces_file>{folder / f'{trial}_so_StaticOptimization_force.sto'}</forces_file>
<joint_names>GlenoHumeral</joint_names><apply_on_bodies>child</apply_on_bodies>
<express_in_frame>ground</express_in_frame></JointReaction>""")


def columns(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    table = opensim.TimeSeriesTable(str(path))
    matrix = table.getMatrix()  # to_numpy of the temporary alone crashes (double free)
    data = np.array(matrix.to_numpy())
    return np.array(table.getIndependentColumn()), dict(zip(table.getColumnLabels(), data.T))


def collect(trial: str, folder: Path) -> list[str]:
    t, activation = columns(folder / f"{trial}_so_StaticOptimization_activation.sto")
    _, force = columns(folder / f"{trial}_so_StaticOptimization_force.sto")
    t_jr, reaction = columns(folder / f"{trial}_jr_JointReaction_ReactionLoads.sto")
    prefix = "GlenoHumeral_on_humerus_in_ground_f"
    jrf = np.linalg.norm(np.column_stack([reaction[prefix + a] for a in "xyz"]), axis=1)
    model = opensim.Model(str(model_file(trial)))  # alive while its muscles are read
    muscles = model.getMuscles()
    max_force = {muscles.get(k).getName(): muscles.get(k).getMaxIsometricForce()
                 for k in range(muscles.getSize())}
    log = (folder / "opensim.log").read_text()
    violation = {round(float(a), 6): float(b) for a, b in VIOLATION.findall(log)}
    rows = []
    for i, ti in enumerate(t):
        cells = [trial, f"{ti:.4f}", f"{np.interp(ti, t_jr, jrf):.3f}",
                 f"{violation.get(round(ti, 6), float('nan')):.4g}"]
        for names in CHANNELS.values():
            total = sum(max_force[m] for m in names)
            cells.append(f"{sum(activation[m][i] * max_force[m] for m in names) / total:.5f}")
            cells.append(f"{sum(force[m][i] for m in names) / total:.5f}")
        rows.append("\t".join(cells))
    return rows


def kept_rows(trials: list[str]) -> list[str]:
    """The rows of OUT for the trials not being run, so that a run of some trials adds to it."""
    if not OUT.exists():
        return []
    return [line for line in OUT.read_text().splitlines()[3:] if line.split("\t")[0] not in trials]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--results", default="/tmp/shoulder_mj_real_subject_opensim",
                        help="folder of the per-trial OpenSim results (reused when present)")
    parser.add_argument("--trials", default=",".join(TRIALS))
    args = parser.parse_args()
    header = ["trial", "time", "jrf_n", "violation"]
    header += [f"{kind}_{c}" for c in CHANNELS for kind in ("a", "f")]
    trials = args.trials.split(",")
    rows = kept_rows(trials)
    for trial in trials:
        folder = Path(args.results) / trial
        if not (folder / f"{trial}_jr_JointReaction_ReactionLoads.sto").exists():
            folder.mkdir(parents=True, exist_ok=True)
            start = time.perf_counter()
            run(trial, folder)
            print(f"{trial}: {time.perf_counter() - start:.0f} s", flush=True)
        rows += collect(trial, folder)
    rows.sort(key=lambda row: TRIALS.index(row.split("\t")[0]))  # stable: frames keep order
    OUT.write_text("# OpenSim 4.6 SO + JointReaction of the subject-scaled TSM, every 10th frame "
                   "(benchmarks/real_subject_opensim.py)\n# a_: SO activation, f_: SO force / max "
                   "isometric force, max-isometric-force weighted over the channel's muscles; "
                   "violation: SO's constraint violation\n" + "\t".join(header) + "\n"
                   + "\n".join(rows) + "\n")
    print(f"wrote {OUT} ({len(rows)} frames)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
