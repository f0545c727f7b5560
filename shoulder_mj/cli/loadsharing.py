"""`shoulder-mj analyze`: inverse dynamics, SLS or EALS, GH joint reaction and stability along a
motion (SPEC §2); files and columns in docs/loadsharing.md."""

from __future__ import annotations

from pathlib import Path

from shoulder_mj.choices import METHODS, STRENGTHS
from shoulder_mj.cli.common import (add_model_options, model_from_args, motion_from_argument,
                                    number, strings_per_group)
from shoulder_mj.io.progress import progress_bar


def cmd_analyze(args) -> None:
    import numpy as np

    from shoulder_mj.workflows.analysis import analyze
    from shoulder_mj.model.skeleton import Skeleton

    out = Path(args.out)
    model = model_from_args(args)
    skeleton = Skeleton(model)
    motion = motion_from_argument(args.motion, skeleton)
    analysis = analyze(model, motion, method=args.method, load_kg=args.load_kg,
                       emg=None if args.emg is None else Path(args.emg), epsilon=args.epsilon,
                       per_frame_epsilon=args.per_frame_epsilon,
                       stability=not args.no_stability, reserves=args.reserves,
                       strength=args.strength, strings=args.strings, project=args.project,
                       progress=progress_bar(f"analyze {args.method}"))
    summary, result = analysis.summary, analysis.result
    title = f"{summary['method']} on {Path(args.motion).name}, {args.load_kg:g} kg in the hand"
    settings = {k: v for k, v in vars(args).items() if k not in ("func", "command")}
    files = analysis.save(out, plots=not args.no_plots, title=title, settings=settings,
                          reserves_option="--reserves")
    line = f"{summary['method']}: {summary['solved_frames']}/{summary['frames']} frames solved"
    if summary["jrf_peak_n"] is not None:
        line += (f", peak JRF {summary['jrf_peak_n']:.0f} N ({100 * summary['jrf_peak_bw']:.0f} %"
                 f" BW) at {summary['jrf_peak_elevation_deg']:.0f}° elevation")
    if result.epsilon is not None:
        line += f", epsilon {np.max(result.epsilon):.3g}"
    print(line)
    for path in files.values():
        print(path)


def register(subparsers) -> None:
    """Add `analyze` to the `shoulder-mj` sub-commands."""
    p = subparsers.add_parser("analyze", help="muscle forces (SLS, or EALS with excitations), GH "
                              "joint reaction and stability along a motion")
    p.add_argument("--motion", required=True,
                   help="a preset (scapular-abduction, frontal-abduction, sagittal-flexion) or a "
                   "motion .mot (`shoulder-mj motion`, `ik`)")
    p.add_argument("--out", required=True, help="output folder")
    add_model_options(p)
    p.add_argument("--strings", type=strings_per_group,
                   help="strings per muscle group (1..20; default: the "
                   "data file's)")
    p.add_argument("--load-kg", type=number(low=0), default=0.0,
                   help="mass held in the hand [kg], 8 cm beyond the wrist")
    p.add_argument("--method", choices=METHODS, default=METHODS[0])
    p.add_argument("--emg", help="excitations .sto (`shoulder-mj emg process` or "
                   "`emg synthetic`), for --method eals")
    p.add_argument("--epsilon", type=number(low=0),
                   help="EALS epsilon (default: the smallest feasible)")
    p.add_argument("--per-frame-epsilon", action="store_true",
                   help="the smallest feasible epsilon of each frame instead of the motion's")
    p.add_argument("--no-stability", action="store_true", help="no GH stability cone")
    p.add_argument("--strength", choices=STRENGTHS, default=STRENGTHS[0],
                   help="the strings' strength: force-length (default: K PCSA f_L cos α at the "
                        "string's length) or constant (K PCSA, Eq 2.12 as the thesis prints it)")
    p.add_argument("--reserves", action="store_true",
                   help="reserve torques (one per coordinate, costly) so every frame solves")
    p.add_argument("--project", action="store_true",
                   help="solve the scapula of a motion file onto the thorax (Φ = 0) instead of "
                   "rejecting a motion beyond |Φ| 1e-5")
    p.add_argument("--no-plots", action="store_true",
                   help="no figures, no animated view.html, no report.html")
    p.set_defaults(func=cmd_analyze, outputs=(("out", "folder"),))
