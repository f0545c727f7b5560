"""`shoulder-mj study --parameter P --out DIR`: the parameter study of thesis Fig 2.5 (SPEC §3);
files and defaults in docs/study.md."""

from __future__ import annotations

import argparse

from shoulder_mj.cli.common import number, strings_per_group
from shoulder_mj.io.progress import progress_bar


def cmd_study(args: argparse.Namespace) -> None:
    from shoulder_mj.model.definition import load_model
    from shoulder_mj.workflows.study import run_study

    study = run_study(args.parameter, args.values, args.samples, duration=args.duration,
                      strings=args.strings, model=load_model(args.model),
                      progress=progress_bar("study"), jobs=args.jobs, dask=args.dask)
    print(study.format_table())
    for path in study.write(args.out).values():
        print(path)


def register(subparsers) -> None:
    """Add `study` to the `shoulder-mj` sub-commands (the study module loads on use)."""
    p = subparsers.add_parser("study", help="JRF along scapular-plane abduction for variants of "
                              "one subject parameter (thesis Fig 2.5)")
    p.add_argument("--parameter", required=True,
                   help="gender, height, weight, glenoid-inclination or rc-pcsa")
    p.add_argument("--values", nargs="+", metavar="VALUE",
                   help="the variants (default: the thesis's, docs/study.md): gender words, "
                   "height [m], weight [kg], change of the glenoid inclination [deg, + = fossa "
                   "facing further down], rotator-cuff PCSA [%% of the generic]")
    p.add_argument("--samples", type=number(int, low=2), default=151, help="frames of the motion")
    p.add_argument("--duration", type=number(low=0, open_low=True), default=5.0,
                   help="motion duration [s]")
    p.add_argument("--strings", type=strings_per_group,
                   help="strings per muscle group (1..20; default: the "
                   "data file's)")
    p.add_argument("--model", help="model data file (default: the built-in generic model)")
    p.add_argument("--jobs", type=number(int, low=1),
                   help="variants at a time, each in its own process (default: every core)")
    p.add_argument("--dask", metavar="ADDRESS",
                   help="run the variants on a Dask scheduler, or 'local' (LocalCluster; the "
                   "[cluster] extra)")
    p.add_argument("--out", required=True, help="folder for study_<parameter>.csv/.json/.png")
    p.set_defaults(func=cmd_study, outputs=(("out", "folder"),))
