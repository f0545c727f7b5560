"""`ik` side by side with OpenSim 4.6 inverse kinematics on the same markers (issue 12).

The same TRC for both: the ISB marker set (IJ PX C7 T8 SC AC AA EM EL US RS) of the generic
subject (no scaling on either side), the scapular-abduction preset 20 -> 120° in 9.99 s at 100 Hz
(1000 frames), 2 mm Gaussian noise, thorax-fixed (OpenSim's exported model has the thorax on
the ground). OpenSim: our model exported as .osim (`export --format osim`: the 21 landmarks as
markers, the scapulothoracic constraints as gliders since issue 27, coordinate couplers when
README_mocap.md's figures were measured), `InverseKinematicsTool`, weight
1 per marker, the TRC as it is (no filtering). Ours: `ik` without filtering (`--filter none`) and
without smoothing, to compare the solvers; once as the thesis does it (GH, TS, AI estimated and
fitted with weight 1), once with the estimates weighted 0 (`--weights`: GH = 0, TS = 0, AI = 0),
fitting the markers alone as OpenSim does. Both results read back by `kinematics.read_motion`
(OpenSim's coordinate-only .mot in degrees through the same reader `analyze --motion` uses);
errors are scapula and humerus orientations against the true motion.

Run (needs the opensim venv, which also has shoulder_mj's dependencies):
    OPENBLAS_NUM_THREADS=1 taskset -c 0 PYTHONPATH=$PWD \
        /work/venvs/opensim/bin/python benchmarks/opensim_ik_side_by_side.py
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from mocap_pipeline import orientation_error  # noqa: E402

from shoulder_mj.export import OSIM_FILE, export_model  # noqa: E402
from shoulder_mj.kinematics.reconstruction import prepare_markers, reconstruct  # noqa: E402
from shoulder_mj.kinematics.motion import read_motion  # noqa: E402
from shoulder_mj.io.markers import read_markers, write_trc  # noqa: E402
from shoulder_mj.model.definition import load_model  # noqa: E402
from shoulder_mj.model.skeleton import Skeleton  # noqa: E402
from shoulder_mj.kinematics.synthetic_markers import synthetic_trial  # noqa: E402

ISB = ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL", "US", "RS")


def opensim_ik(osim: Path, trc: Path, out: Path, markers: tuple[str, ...],
               start: float, end: float) -> float:
    """Run OpenSim's InverseKinematicsTool; returns the wall time [s] of tool.run()."""
    import opensim

    model = opensim.Model(str(osim))
    model.initSystem()
    tool = opensim.InverseKinematicsTool()
    tool.setModel(model)
    tool.setMarkerDataFileName(str(trc))
    tool.setStartTime(start)
    tool.setEndTime(end)
    tool.setOutputMotionFileName(str(out))
    tasks = tool.getIKTaskSet()
    for name in markers:
        task = opensim.IKMarkerTask()
        task.setName(name)
        task.setWeight(1.0)
        task.setApply(True)
        tasks.cloneAndAppend(task)
    begin = time.perf_counter()
    tool.run()
    return time.perf_counter() - begin


def main() -> None:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    print(f"load average before: {os.getloadavg()[0]:.1f} (2 cores)", file=sys.stderr)
    model = load_model()
    folder = Path(tempfile.mkdtemp())
    osim = export_model(model, folder, None, ("osim",))[OSIM_FILE]
    ones = dict.fromkeys(("thorax", "clavicle", "scapula", "humerus", "ulna", "radius"), 1.0)
    trial = synthetic_trial(model, ones, ISB, duration=9.99, seed=0, lab_frame=False)
    trc = folder / "trial.trc"
    write_trc(trc, trial.markers, units="mm")
    skeleton = Skeleton(model)

    runs = []
    for label, weights in (("shoulder_mj ik, GH TS AI estimated (thesis)", None),
                           ("shoulder_mj ik, estimates weighted 0 (markers only)",
                            {"GH": 0.0, "TS": 0.0, "AI": 0.0})):
        begin = time.perf_counter()
        prepared = prepare_markers(read_markers(trc), skeleton, cutoff=None)
        q = reconstruct(prepared, skeleton, weights=weights).result.q
        runs.append((label, q, time.perf_counter() - begin))
    seconds = opensim_ik(osim, trc, folder / "opensim_ik.mot", ISB, float(trial.markers.time[0]),
                         float(trial.markers.time[-1]))
    runs.append(("OpenSim 4.6 IK, exported .osim",
                 read_motion(folder / "opensim_ik.mot", skeleton, cutoff=0.0).q, seconds))
    n = trial.motion.time.size
    print("| solver | frames | time [s] | frames/s | scapula rms / max [deg] | "
          "humerus rms / max [deg] |")
    print("|---|---|---|---|---|---|")
    for label, q, elapsed in runs:
        scapula = orientation_error(skeleton, q, skeleton, trial.motion.q[:len(q)], "scapula")
        humerus = orientation_error(skeleton, q, skeleton, trial.motion.q[:len(q)], "humerus")
        print(f"| {label} | {len(q)} | {elapsed:.2f} | {len(q) / elapsed:.0f} | "
              f"{scapula[0]:.1f} / {scapula[1]:.1f} | {humerus[0]:.1f} / {humerus[1]:.1f} |")
    print(f"load average after: {os.getloadavg()[0]:.1f}; {n} frames", file=sys.stderr)


if __name__ == "__main__":
    main()
