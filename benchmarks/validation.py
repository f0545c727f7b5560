"""The project's one validation table (issue 25): the model against every outside reference in one
run, so that a change to the model data, muscle paths or load sharing shows before and after on
all rows (HOUSE.md: put both in the commit message).

    python benchmarks/validation.py                       # all rows, about 4 min on one core
    python benchmarks/validation.py --rows gh-reaction,moment-arms --before old.json

Writes benchmarks/validation.md (the table) and benchmarks/validation.json (the numbers; give an
earlier one as --before to get a before column). Rows: landmark distances and moment arms beside
the Seth et al. 2019 thoracoscapular model (TSM; its moment arms from
benchmarks/moment_arms_tsm.txt, posed on our landmarks: rerun that in the OpenSim venv when the
landmarks change), the GH reaction
beside the thesis (Fig 2.5) and the TSM in OpenSim (benchmarks/gh_reaction_side_by_side.json),
the issue-25 band, the real subject's marker residuals and scapula turn (`shoulder-mj ik --scale
auto` on Seth 2019 ABD02; needs ../shared), the EMG agreement over its 12 trials (read from
benchmarks/real_subject.txt, issue 24) and the six-DOF head translation (SPEC §6 scenario). A
row whose reference is absent says so; nothing is guessed.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
REPO = HERE.parent
# ../shared beside the repository (or beside a worktree's parent folder); absent for users
SHARED = next((p / "shared" for p in REPO.parents if (p / "shared" / "data").is_dir()),
              REPO.parent / "shared")
SETH = SHARED / "data" / "seth2019"
sys.path.insert(0, str(HERE))

from moment_arms_report import HT_MUSCLES, anatomical_tables  # noqa: E402

from shoulder_mj.dynamics.loadsharing import LoadSharing  # noqa: E402
from shoulder_mj.export import MJCF_FILE, export_model  # noqa: E402
from shoulder_mj.kinematics.rhythm import preset_motion  # noqa: E402
from shoulder_mj.kinematics.scaling import glenoid_angles  # noqa: E402
from shoulder_mj.model.definition import ShoulderModel, load_model  # noqa: E402
from shoulder_mj.model.muscle_paths import MusclePaths  # noqa: E402
from shoulder_mj.model.skeleton import Skeleton  # noqa: E402

# TSM at its default pose, OpenSim 4.6 (../shared/TOOLCHAIN.md) [mm]
TSM_DISTANCES_MM = {("AA", "TS"): 132.0, ("TS", "AI"): 117.0, ("AA", "AI"): 176.0,
                    ("C7", "T8"): 188.0, ("IJ", "PX"): 179.0}
THESIS_JRF = "276 N at 20°, 422 N at 60°, peak 585 N (69.8 % BW) at 122° (thesis Fig 2.5, SPEC §3)"
GH_BAND_BW = (0.40, 0.80)  # issue 25: unloaded scapular abduction at 90°
ELEVATIONS = (20, 60, 90, 120, 150)
SETH_MARKER_SET = HERE.parent / "examples" / "marker_sets" / "seth2019.toml"
REAL_SUBJECT = HERE / "real_subject.txt"  # benchmarks/real_subject.py (issue 24)
# SPEC §6: the thesis's six-DOF scenario
THESIS_HHT = "IS range ≈ 2.5 mm (up to 90°, then down), PA < 0.5 mm, ML < 1.2 mm; 660 N at 90°"


@dataclass(frozen=True)
class Row:
    """One line of the table: what, our value(s), the reference, its source, and whether a
    stated target is met (None: no target, only a comparison)."""

    check: str
    ours: str
    reference: str
    source: str
    met: bool | None = None


@dataclass
class Context:
    """Built once: the default model, its skeleton and muscle paths (exported MJCF)."""

    model: ShoulderModel
    skeleton: Skeleton
    paths: MusclePaths

    @classmethod
    def default(cls) -> Context:
        model = load_model()
        with tempfile.TemporaryDirectory() as folder:
            paths = MusclePaths.from_file(export_model(model, folder)[MJCF_FILE])
        return cls(model, Skeleton(model), paths)


def landmark_rows(ctx: Context) -> list[Row]:
    lm = ctx.model.landmarks
    rows = []
    for (a, b), theirs in TSM_DISTANCES_MM.items():
        ours = 1e3 * float(np.linalg.norm(lm[a] - lm[b]))
        rows.append(Row(f"landmarks: {a}–{b} at rest [mm]", f"{ours:.1f} ({ours - theirs:+.1f})",
                        f"{theirs:.0f}", "TSM default pose, OpenSim 4.6 (TOOLCHAIN.md)"))
    angles = glenoid_angles(lm)
    rows.append(Row("glenoid α_GI / α_GV (Eq 2.15, docs/scaling.md sign) [deg]",
                    f"{np.degrees(angles.inclination):.1f} / {np.degrees(angles.version):.1f}",
                    "α_GI 7 (thesis's sign: + = fossa up)", "thesis section 2.2.6"))
    return rows


def tsm_moment_arms(path: Path = HERE / "moment_arms_tsm.txt") -> dict[str, dict[str, list]]:
    """The TSM's columns of moment_arms_tsm.txt: {table caption: {muscle: [mm at 15..120°]}}."""
    tables: dict[str, dict[str, list]] = {}
    caption = None
    for line in path.read_text().splitlines():
        if line.startswith(("scapular-abduction", "sagittal-flexion")):
            caption = line.split(" (")[0].split(", humerothoracic")[0]
            tables[caption] = {}
        elif caption and "|" in line and line.split()[0] in HT_MUSCLES:
            name, rest = line.split(maxsplit=1)
            tables[caption][name] = [float(v) for v in rest.split("|")[1].split()]
    return tables


def moment_arm_rows(ctx: Context) -> list[Row]:
    theirs = tsm_moment_arms()
    ours = anatomical_tables(ctx.model, ctx.paths)
    rows = []
    for motion, table in ours.items():
        for quantity, label in (("elevation", "abduction" if "abduction" in motion else "flexion"),
                                ("external_rotation", "external rotation")):
            tsm = theirs.get(f"{motion}, {label}")
            if tsm is None:
                rows.append(Row(f"moment arms {motion} {label}", "—", "missing",
                                "rerun benchmarks/moment_arms_tsm.py"))
                continue
            diff = np.array([[row["anatomical"][m][quantity] - t for row, t in
                              zip(table["rows"], tsm[m])] for m in HT_MUSCLES])
            worst = int(np.argmax(np.abs(diff).max(axis=1)))
            rows.append(Row(
                f"moment arms vs TSM: {motion} {label}, 18 muscles × 15–120° [mm]",
                f"mean abs Δ {np.abs(diff).mean():.1f}, {int((np.abs(diff) > 10).sum())}/"
                f"{diff.size} beyond 10; worst {HT_MUSCLES[worst]} "
                f"{diff[worst][np.argmax(np.abs(diff[worst]))]:+.1f}",
                "TSM (Seth et al. 2019) posed on our landmarks",
                "benchmarks/moment_arms_tsm.txt (OpenSim 4.6)"))
    return rows


def gh_reaction(ctx: Context, hand_load_kg: float = 0.0):
    """SLS (the default LoadSharing) along the scapular-abduction preset, elbow extended."""
    motion = preset_motion("scapular-abduction", skeleton=ctx.skeleton)
    sharing = LoadSharing(ctx.model, ctx.paths, ctx.skeleton, hand_load_kg=hand_load_kg)
    return sharing.sls(motion.time, motion.q, motion.qdot, motion.qddot, strict=False)


def at_elevation(result, degrees: float) -> float:
    """JRF [N] at a humerothoracic elevation, interpolated along the (monotonic) preset."""
    return float(np.interp(np.radians(degrees), result.elevation, result.jrf))


def gh_reaction_rows(ctx: Context) -> list[Row]:
    unloaded, loaded = gh_reaction(ctx), gh_reaction(ctx, 2.0)
    bw = unloaded.body_weight
    values = [at_elevation(unloaded, a) for a in ELEVATIONS]
    peak = int(np.nanargmax(unloaded.jrf))
    peak_deg = float(np.degrees(unloaded.elevation[peak]))
    at90, at120 = values[2], values[3]
    rows = [Row("GH reaction, unloaded scapular abduction, SLS: 20/60/90/120/150° [N]",
                " / ".join(f"{v:.0f}" for v in values) + f"; peak {unloaded.jrf[peak]:.0f} N "
                f"({100 * unloaded.jrf[peak] / bw:.0f} % BW) at {peak_deg:.0f}°",
                THESIS_JRF, "thesis Fig 2.5")]
    side = HERE / "gh_reaction_side_by_side.json"
    if side.exists():
        columns = json.loads(side.read_text())["columns"]
        listed = lambda name: " / ".join(  # noqa: E731
            "failed" if v is None else f"{v:.0f}" for v in columns[name])
        rows.append(Row("GH reaction vs TSM, quasi-static, same postures 20/60/90/120/150°: "
                        "our SLS; our .osim in OpenSim SO + JointReaction [N]",
                        f"{listed('shoulder_mj SLS (force-length)')}; "
                        f"{listed('OpenSim SO + JR, our .osim')}",
                        f"TSM in OpenSim SO + JointReaction: {listed('OpenSim SO + JR, TSM')}",
                        "benchmarks/gh_reaction_side_by_side.json (OpenSim 4.6)"))
    else:
        rows.append(Row("GH reaction vs TSM (OpenSim SO)", "—", "pending",
                        "run benchmarks/gh_reaction_side_by_side.py"))
    low, high = GH_BAND_BW
    rows += [
        Row("band: GH reaction at 90° [% BW]", f"{100 * at90 / bw:.1f}",
            f"{100 * low:.0f}–{100 * high:.0f}", "issue 25 (published models, implants)",
            low <= at90 / bw <= high),
        Row("band: elevation of the maximum [deg]", f"{peak_deg:.1f}", "≥ 100",
            "issue 25 (instrumented implants: still rising above 90°)", peak_deg >= 100.0),
        Row("band: reaction at 120° / at 90°", f"{at120 / at90:.2f}", "≥ 0.8", "issue 25",
            at120 >= 0.8 * at90),
        Row("2 kg in the hand, elbow extended: frames solved without reserves",
            f"{sum(s == 'solved' for s in loaded.status)}/{len(loaded.status)}; peak "
            f"{np.nanmax(loaded.jrf):.0f} N", "all", "issue 25",
            all(s == "solved" for s in loaded.status)),
    ]
    return rows


def marker_rows(ctx: Context) -> list[Row]:
    """`shoulder-mj ik --scale auto` on Seth 2019 ABD02 with examples/marker_sets/seth2019.toml:
    the RMS residual per marker and the scapula's turn from the measured AA-TS-AI triangle."""
    trial = SETH / "markers" / "ABD02.trc"
    if not trial.exists():
        return [Row("real subject: marker residuals", "—", "skipped: no ../shared/data/seth2019",
                    "Seth et al. 2019")]
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "abd02.mot"
        subprocess.run([sys.executable, "-m", "shoulder_mj.cli.main", "ik", str(trial),
                        "--mapping", str(SETH_MARKER_SET), "--scale", "auto", "--out", str(out)],
                       check=True, capture_output=True, env={**os.environ, "MPLBACKEND": "Agg"})
        report = (Path(folder) / "abd02_report.txt").read_text()
    residuals = {m.group(1): float(m.group(2)) for m in re.finditer(
        r"^\s+(\S+)\s+([\d.]+)\s+[\d.]+$", report.split("residual per marker")[1], re.M)}
    turn = re.search(r"scapula turn .*: rms ([\d.]+), max ([\d.]+)", report)
    listed = ", ".join(f"{k} {v:.1f}" for k, v in residuals.items())
    return [Row("real subject ABD02 (`ik --scale auto`): RMS marker residual [mm]", listed,
                "OpenSim IK of the subject-scaled TSM on ABD02: GH 6.8, TS 10.9, AA 8.6, AI 21.0, "
                "EL 4.0, elbow centre 4.5", "benchmarks/real_subject_ik.txt (OpenSim 4.6)"),
            Row("real subject ABD02: scapula turn from the measured AA–TS–AI triangle, RMS [deg]",
                f"{turn.group(1)} (max {turn.group(2)})",
                "OpenSim IK of the TSM, same measure: 11.3; target ≤ 5 (issue 24)",
                "benchmarks/real_subject_ik.txt (OpenSim 4.6)", float(turn.group(1)) <= 5.0)]


def emg_agreement_rows(ctx: Context) -> list[Row]:
    """The 12 trials' EMG agreement from benchmarks/real_subject.py's last output (that run takes
    about 6 CPU-minutes and OpenSim's SO about an hour: read, not rerun, here)."""
    if not REAL_SUBJECT.exists():
        return [Row("real subject: EMG agreement", "—", "absent: run benchmarks/real_subject.py",
                    "Seth et al. 2019 emg/")]
    found = re.search(r"Over the (\d+) trials with both tools, the median of the trials' median "
                      r"r: SLS ([-\d.]+), EALS ([-\d.]+), OpenSim SO ([-\d.]+)",
                      " ".join(REAL_SUBJECT.read_text().split()))
    n, sls, eals, so = found.groups()
    return [Row(f"real subject: EMG agreement, median over {n} trials of the median Pearson r "
                "over 14 channels: SLS / EALS", f"{sls} / {eals}",
                f"OpenSim SO of the subject-scaled TSM: {so}; goal SLS above it (issue 24)",
                "benchmarks/real_subject.txt (Seth et al. 2019 emg/; OpenSim 4.6)",
                float(sls) > float(so))]


def head_translation_rows(ctx: Context) -> list[Row]:
    from shoulder_mj.forward.simulate import ScenarioOptions, at_elevations, simulate

    run = simulate(ScenarioOptions(gh="6dof"), ctx.model)["6dof"]
    r = run.result
    reached = np.degrees(run.elevation.max())
    ranges = np.ptp(r.gh_translation, axis=0) * 1e3
    force = at_elevations(run, np.linalg.norm(run.joint_force, axis=1), (90.0,))["90"]
    return [Row("six-DOF scenario: head translation ranges IS / PA / ML [mm]; contact force at "
                "90° [N]", f"{ranges[0]:.2f} / {ranges[1]:.2f} / {ranges[2]:.2f}; "
                f"{'—' if force is None else f'{force:.0f}'} (reached {reached:.0f}°)",
                THESIS_HHT, "SPEC §6 (thesis ch. 3)")]


ROWS: dict[str, Callable[[Context], list[Row]]] = {
    "landmarks": landmark_rows,
    "moment-arms": moment_arm_rows,
    "gh-reaction": gh_reaction_rows,
    "markers": marker_rows,
    "emg": emg_agreement_rows,
    "head-translation": head_translation_rows,
}


def markdown(rows: list[Row], before: dict[str, str], seconds: dict[str, float]) -> str:
    mark = {True: "met", False: "**not met**", None: ""}
    head = "| check | ours |" + (" before |" if before else "") + " reference | source | target |"
    lines = ["# Validation table (python benchmarks/validation.py)", "",
             "Generated; rerun after any change to the model data, muscle paths or load "
             "sharing and put before/after in the commit message.", "", head,
             "|" + "---|" * (5 + bool(before))]
    for r in rows:
        old = f" {before.get(r.check, '—')} |" if before else ""
        lines.append(f"| {r.check} | {r.ours} |{old} {r.reference} | {r.source} | "
                     f"{mark[r.met]} |")
    lines += ["", "Seconds per group of rows: " + ", ".join(f"{k} {v:.0f}"
                                                         for k, v in seconds.items())]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rows", default=",".join(ROWS),
                        help=f"comma-separated groups of rows (default all: {', '.join(ROWS)})")
    parser.add_argument("--before", type=Path, help="an earlier validation.json: adds a column")
    parser.add_argument("--out", type=Path, default=HERE / "validation.md")
    args = parser.parse_args(argv)
    chosen = [r.strip() for r in args.rows.split(",") if r.strip()]
    unknown = [r for r in chosen if r not in ROWS]
    if unknown:
        parser.error(f"unknown rows {', '.join(unknown)}; known: {', '.join(ROWS)}")
    before = {}
    if args.before is not None:
        before = {r["check"]: r["ours"] for r in json.loads(args.before.read_text())["rows"]}
    ctx = Context.default()
    rows, seconds = [], {}
    for name in chosen:
        start = time.perf_counter()
        rows += ROWS[name](ctx)
        seconds[name] = time.perf_counter() - start
        print(f"{name}: {seconds[name]:.0f} s", file=sys.stderr)
    args.out.write_text(markdown(rows, before, seconds))
    args.out.with_suffix(".json").write_text(json.dumps(
        {"rows": [asdict(r) for r in rows], "seconds": seconds}, indent=1) + "\n")
    print(args.out.read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
