"""`shoulder-mj scale subject.toml --out DIR`: the generic model scaled to a subject (SPEC §3),
exported as URDF and MJCF (same names and contracts as `shoulder-mj export`) with
DIR/subject_summary.json."""

from __future__ import annotations

import argparse
from pathlib import Path

from shoulder_mj.cli.common import add_format_option, strings_per_group


def cmd_scale(args: argparse.Namespace) -> None:
    from shoulder_mj.cli.common import export_formats
    from shoulder_mj.errors import InvalidParameterError
    from shoulder_mj.model.definition import load_model
    from shoulder_mj.export import export_model
    from shoulder_mj.kinematics.scaling import SUMMARY_FILE, scale, scale_to_markers, write_summary
    from shoulder_mj.model.subject import read_subject

    model = load_model(args.model)
    if args.from_markers:
        from shoulder_mj.io.markers import marker_definitions, read_marker_mapping, read_markers

        mapping = read_marker_mapping(args.mapping) if args.mapping else None
        markers = read_markers(args.from_markers, mapping)
        subject = read_subject(args.subject, model) if args.subject else None
        scaling = scale_to_markers(model, markers, marker_definitions(markers.names, mapping),
                                   subject, str(args.from_markers))
    elif args.subject:
        scaling = scale(model, read_subject(args.subject, model))
    else:
        raise InvalidParameterError("give a subject file, --from-markers FILE, or both")
    paths = export_model(scaling, args.out, args.strings, export_formats(args))
    paths[SUMMARY_FILE] = write_summary(scaling, Path(args.out) / SUMMARY_FILE)
    for path in paths.values():
        print(path)


def register(subparsers) -> None:
    """Add `scale` to the `shoulder-mj` sub-commands."""
    p = subparsers.add_parser("scale", help="scale the model to a subject (subject.toml) and "
                              "export it")
    p.add_argument("subject", nargs="?", help="subject TOML file (see examples/subject.toml); "
                   "with --from-markers it sets masses and strengths only (default generic)")
    p.add_argument("--from-markers", metavar="FILE", help="marker file (.trc/.c3d): per-segment "
                   "factors from the distances of markers on one segment (docs/scaling.md)")
    p.add_argument("--mapping", help="TOML [markers] mapping for --from-markers")
    p.add_argument("--out", required=True, help="folder for the URDF, MJCF and summary")
    p.add_argument("--model", help="model data file to scale (default: the built-in generic)")
    p.add_argument("--strings", type=strings_per_group, help="strings per muscle group (1..20)")
    add_format_option(p)
    p.set_defaults(func=cmd_scale, outputs=(("out", "folder"),))
