"""`ik --scale auto` on the 12 real trials of Seth et al. (2019) beside OpenSim 4.6 IK of the
subject-scaled TSM on the same markers (issue 24, the kinematics half; data: ../shared/data/
seth2019, CC BY 4.0, cite as its README says).

Per trial, ours: `shoulder-mj ik TRIAL.trc --mapping/--weights examples/marker_sets/seth2019.toml
--scale auto` (the subject fitted to the trial, written as TRIAL_subject.toml), timed end to end
(reading, fit, filter, IK, smoothing, files); then `ik --subject TRIAL_subject.toml` (the subject
known, no fit), timed; with --chain also `analyze --subject` and `view --subject` on the files
`ik` wrote. OpenSim: InverseKinematicsTool with the authors' IKSetup_2019.xml (their weights) on
TSM_subject_noWeight.osim (2 kg trials: TSM_subject_2kgWeight.osim), timed around tool.run(),
with its model marker locations reported. Both sides: rms residual per marker (distance of the
model point to the marker over all frames), the scapula turn (rotation angle between the model's
and the measured AA-TS-AI triangles, `reconstruction.scapula_turn_error`'s measure, rms over
frames), frames not converged. Times are CPU seconds of this process (process_time: other jobs on
the shared machine inflate them less than wall time) and wall seconds.

Run, one core (OpenSim runs in a subprocess of the interpreter given by --opensim):
    OPENBLAS_NUM_THREADS=1 taskset -c 0 python benchmarks/real_subject_ik.py [--chain] \
        [--opensim /work/venvs/opensim/bin/python] [TRIAL ...]
Without --opensim the OpenSim rows are left out.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import contextlib  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "seth2019"
MARKER_SET = ROOT / "examples" / "marker_sets" / "seth2019.toml"
TRIALS = tuple(f"{task}{rep}" for task in ("ABD", "FLX", "SHRUG") for rep in ("02", "03", "22",
                                                                              "23"))
MARKERS = ("gu", "ts", "aa", "ai", "EpL", "centelbow")
OURS = {"gu": "GH", "ts": "TS", "aa": "AA", "ai": "AI", "EpL": "EL", "centelbow": "centelbow"}
OPENSIM_TARGETS_MM = {"gu": 8.4, "ts": 12.0, "aa": 6.1, "ai": 19.6, "EpL": 5.0, "centelbow": 5.0}
"""OpenSim's figures quoted by issue 24 (the epicondyles 5 mm)."""


def timed(argv: list[str]) -> tuple[int, float, float, str]:
    """Run one CLI command quietly: exit code, CPU and wall seconds, its stdout."""
    from shoulder_mj.cli.main import main as cli

    out = io.StringIO()
    cpu, wall = time.process_time(), time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        code = cli(argv)
    return code, time.process_time() - cpu, time.perf_counter() - wall, out.getvalue()


def turn_rms_deg(model: dict[str, np.ndarray], measured: dict[str, np.ndarray]) -> float:
    """rms over frames of the angle between two AA-TS-AI triangles (``triangle_frames``)."""
    from shoulder_mj.kinematics.reconstruction import triangle_frames

    a = triangle_frames(*(model[c] for c in ("aa", "ts", "ai")))
    b = triangle_frames(*(measured[c] for c in ("aa", "ts", "ai")))
    relative = np.einsum("nji,njk->nik", a, b)
    angle = np.arccos(np.clip((np.trace(relative, axis1=1, axis2=2) - 1) / 2, -1, 1))
    return float(np.degrees(np.sqrt(np.mean(angle**2))))


def ours(trial: str, folder: Path, chain: bool, data: Path) -> dict:
    from shoulder_mj.io.markers import read_trc
    from shoulder_mj.io.storage import read_storage

    trc = data / "markers" / f"{trial}.trc"
    motion = folder / f"{trial}.mot"
    common = ["--mapping", str(MARKER_SET), "--weights", str(MARKER_SET)]
    code, cpu, wall, text = timed(["ik", str(trc), *common, "--scale", "auto", "--out",
                                   str(motion)])
    row: dict = {"ik": code}
    if code:
        return row
    frames = read_trc(trc).time.size
    residuals = read_storage(folder / f"{trial}_residuals.sto")
    row["rms"] = {m: 1e3 * float(np.sqrt(np.mean(residuals.column(OURS[m]) ** 2)))
                  for m in MARKERS}
    report = (folder / f"{trial}_report.txt").read_text()
    row["turn"] = float(report.split("AA-TS-AI triangle [deg]: rms ")[1].split(",")[0])
    row["not_converged"] = int(text.split(" frames not converged")[0].rsplit("; ", 1)[1])
    row["frames"] = frames
    row["fps_fit"] = (frames / cpu, frames / wall)
    subject = folder / f"{trial}_subject.toml"
    code, cpu, wall, _ = timed(["ik", str(trc), *common, "--subject", str(subject), "--out",
                                str(folder / f"{trial}_known.mot")])
    row["fps_known"] = (frames / cpu, frames / wall) if code == 0 else None
    if chain:
        analysis = folder / f"{trial}_analysis"
        row["analyze"] = timed(["analyze", "--motion", str(motion), "--subject", str(subject),
                                "--out", str(analysis), "--no-plots"])[0]
        row["view"] = timed(["view", "--motion", str(motion), "--subject", str(subject),
                             "--html", str(folder / f"{trial}.html")])[0]
    return row


def opensim_run(trial: str, folder: Path, data: Path, start: float, end: float) -> None:
    """In the opensim interpreter: InverseKinematicsTool on the trial, model marker locations
    reported; CPU and wall seconds of tool.run() into FOLDER/opensim_time.json."""
    import opensim

    opensim.Logger.setLevelString("error")
    osim = data / "models" / ("TSM_subject_2kgWeight.osim" if trial[-2] == "2"
                              else "TSM_subject_noWeight.osim")
    model = opensim.Model(str(osim))
    model.initSystem()
    tool = opensim.InverseKinematicsTool(str(data / "IKSetup_2019.xml"))
    tool.setModel(model)
    tool.setMarkerDataFileName(str(data / "markers" / f"{trial}.trc"))
    tool.setStartTime(start)
    tool.setEndTime(end)
    tool.setResultsDir(str(folder))
    tool.setOutputMotionFileName(str(folder / f"{trial}_opensim.mot"))
    tool.set_report_marker_locations(True)
    cpu, wall = time.process_time(), time.perf_counter()
    tool.run()
    (folder / "opensim_time.json").write_text(json.dumps(
        {"cpu": time.process_time() - cpu, "wall": time.perf_counter() - wall}))


def opensim_side(trial: str, folder: Path, data: Path, python: str) -> dict:
    """OpenSim's fit in a subprocess (``opensim_run``), its residuals and scapula turn."""
    from shoulder_mj.io.markers import read_trc
    from shoulder_mj.io.storage import read_storage

    markers = read_trc(data / "markers" / f"{trial}.trc")
    subprocess.run([python, __file__, "--opensim-run", trial, str(folder), "--data", str(data),
                    "--window", repr(float(markers.time[0])), repr(float(markers.time[-1]))],
                   check=True, capture_output=True)
    seconds = json.loads((folder / "opensim_time.json").read_text())
    locations = read_storage(next(folder.glob("*_ik_model_marker_locations.sto")))
    n = min(locations.time.size, markers.time.size)
    model_points = {m: np.column_stack([locations.column(f"{m}_t{a}") for a in "xyz"])[:n]
                    for m in MARKERS}
    measured = {m: markers.marker(m)[:n] for m in MARKERS}
    rms = {m: 1e3 * float(np.sqrt(np.mean(np.sum((model_points[m] - measured[m]) ** 2,
                                                  axis=1)))) for m in MARKERS}
    return {"rms": rms, "turn": turn_rms_deg(model_points, measured),
            "fps": (n / seconds["cpu"], n / seconds["wall"])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trials", nargs="*", default=list(TRIALS))
    parser.add_argument("--chain", action="store_true", help="also analyze and view")
    parser.add_argument("--data", type=Path, default=DATA, help=f"the data set (default {DATA})")
    parser.add_argument("--opensim", help="python interpreter with opensim 4.6")
    parser.add_argument("--opensim-run", nargs=2, metavar=("TRIAL", "FOLDER"),
                        help=argparse.SUPPRESS)
    parser.add_argument("--window", nargs=2, type=float, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.opensim_run:
        opensim_run(args.opensim_run[0], Path(args.opensim_run[1]), args.data, *args.window)
        return
    header = ("| trial | side | " + " | ".join(f"{m} [mm]" for m in MARKERS)
              + " | scapula turn [deg] | frames/s (CPU, wall) | not converged |"
              + (" analyze, view |" if args.chain else ""))
    print(header)
    print("|" + "---|" * (header.count("|") - 1))
    with tempfile.TemporaryDirectory() as tmp:
        for trial in args.trials:
            folder = Path(tmp) / trial
            folder.mkdir()
            row = ours(trial, folder, args.chain, args.data)
            if row["ik"]:
                print(f"| {trial} | shoulder_mj | ik exit code {row['ik']} |")
                continue
            known = row["fps_known"]
            speed = (f"{row['fps_fit'][0]:.0f}, {row['fps_fit'][1]:.0f} (with the fit); "
                     + (f"{known[0]:.0f}, {known[1]:.0f} (subject given)" if known else "-"))
            chain = f" {row['analyze']}, {row['view']} |" if args.chain else ""
            print(f"| {trial} | shoulder_mj | "
                  + " | ".join(f"{row['rms'][m]:.1f}" for m in MARKERS)
                  + f" | {row['turn']:.1f} | {speed} | {row['not_converged']}/{row['frames']} |"
                  + chain, flush=True)
            if args.opensim:
                other = opensim_side(trial, folder, args.data, args.opensim)
                print(f"| {trial} | OpenSim TSM | "
                      + " | ".join(f"{other['rms'][m]:.1f}" for m in MARKERS)
                      + f" | {other['turn']:.1f} | {other['fps'][0]:.0f}, {other['fps'][1]:.0f}"
                      " | - |" + (" - |" if args.chain else ""), flush=True)
    print("\nOpenSim figures quoted by issue 24 [mm]: "
          + ", ".join(f"{m} {v:g}" for m, v in OPENSIM_TARGETS_MM.items()))


if __name__ == "__main__":
    main()
