"""`shoulder-mj simulate`: the muscle-driven six-DOF GH scenario of SPEC §6 (thesis ch. 3);
outputs in docs/contact.md, "Scenario"."""

from __future__ import annotations

import argparse

from shoulder_mj.cli.common import add_model_options, model_from_args, number, strings_per_group
from shoulder_mj.io.progress import progress_bar
from shoulder_mj.choices import CONTROL_PERIOD, GH_CHOICES, PRESETS, SCENARIO_ELEMENTS


HHT_MAGNIFY = 10.0  # the drawn humeral head translation (a few mm) is magnified this much


def _progress():
    """One bar per simulated model."""
    bars: dict[str, object] = {}

    def report(gh: str, step: int, steps: int) -> None:
        bars.setdefault(gh, progress_bar(f"simulate {gh}"))(step, steps)
    return report


def cmd_simulate(args: argparse.Namespace) -> None:
    from shoulder_mj.forward.simulate import simulate_motion

    simulation = simulate_motion(model_from_args(args), args.motion, duration=args.duration,
                                 gh=args.gh, strings=args.strings, load_kg=args.load_kg,
                                 elements=args.elements, stability_margin=args.stability_margin,
                                 control_period=args.control_period, window=args.window,
                                 progress=_progress())
    files = simulation.save(args.out, plots=False)
    if not args.no_plots:
        files.update(_pages(simulation, files, args))
    for path in files.values():
        print(path)


def _pages(simulation, files, args) -> dict:
    """The figures, drawn in a forked process while view.html of the first simulated model
    (head translation ×HHT_MAGNIFY) is written here, then report.html."""
    import tempfile
    from pathlib import Path

    from shoulder_mj.forward.simulate import plot_outputs
    from shoulder_mj.model.mjcf import mjcf_string
    from shoulder_mj.view.viz import scene_of_simulation, write_run_pages

    model, options = simulation.model, simulation.options
    gh, run = next(iter(simulation.runs.items()))
    counts = model.string_counts(options.strings)
    title = f"{options.motion} in {options.duration:g} s, {gh} GH, muscle-driven"
    settings = {k: v for k, v in vars(args).items() if k not in ("func", "command")}
    with tempfile.TemporaryDirectory() as folder:
        mjcf = Path(folder) / "model.xml"
        mjcf.write_text(mjcf_string(model, counts, gh_translations=gh == "6dof"))
        scene = scene_of_simulation(run, mjcf, model, counts, title)
        return write_run_pages(args.out, mjcf, scene, title, settings, simulation.summary,
                               files, lambda: plot_outputs(simulation.runs, model, args.out),
                               magnify=HHT_MAGNIFY)


def register(subparsers) -> None:
    """Add `simulate` to the `shoulder-mj` sub-commands."""
    p = subparsers.add_parser(
        "simulate", help="muscle-driven forward dynamics of a standard motion with the "
        "six-DOF GH joint (SPEC §6): HHT, contact force and pressure, muscle forces")
    p.add_argument("--motion", default="scapular-abduction", choices=tuple(PRESETS))
    p.add_argument("--duration", type=number(low=0, open_low=True), default=7.2,
                   help="motion duration [s]")
    p.add_argument("--gh", default="both", choices=GH_CHOICES,
                   help="six-DOF GH joint, ideal ball joint (3-DOF), or both (default)")
    p.add_argument("--strings", type=strings_per_group,
                   help="strings per muscle group (1..20; default: "
                   "the model's)")
    p.add_argument("--load-kg", type=number(low=0), default=0.0, help="mass held in the hand [kg]")
    p.add_argument("--elements", type=number(int, low=100), default=SCENARIO_ELEMENTS,
                   help="humeral head surface elements of the contact model")
    p.add_argument("--stability-margin", type=number(low=0, high=1, open_low=True),
                   help="also keep the predicted joint load in the stability cone narrowed "
                   "to this fraction of the fossa radii (e.g. 0.15; default: none, the labrum "
                   "and capsule hold the head)")
    p.add_argument("--control-period", type=number(low=0, open_low=True),
                   default=CONTROL_PERIOD, help="solve the muscle tensions every this many "
                   "seconds, held in between (a whole number of 1 ms steps; default "
                   f"{CONTROL_PERIOD:g})")
    p.add_argument("--window", type=number(low=0), nargs=2, metavar=("START", "END"),
                   help="simulate only this part of the motion [s] (head seated at START)")
    p.add_argument("--no-plots", action="store_true",
                   help="no figures, no animated view.html, no report.html")
    add_model_options(p)
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=cmd_simulate, outputs=(("out", "folder"),))
