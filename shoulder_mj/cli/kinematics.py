"""`shoulder-mj motion` (feasible motion generation) and `shoulder-mj ik` (motion reconstruction
from markers), SPEC §4; file formats in docs/kinematics.md."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from shoulder_mj.choices import (CLAVICLE_ROTATIONS, DEFAULT_CUTOFF, DERIVATIVE_CUTOFF,
                                 GH_ESTIMATORS, PRESETS)
from shoulder_mj.cli.common import (add_model_options, model_and_subject, model_from_args,
                                    number, spare_imports_from_collector)
from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.io.progress import progress_bar
from shoulder_mj.names import COORDINATES

if TYPE_CHECKING:
    import numpy as np


def _cutoff(text: str) -> float | str | None:
    """--filter auto | none | HZ as `prepare_markers` takes it (and checks it)."""
    if text in ("auto", "none"):
        return None if text == "none" else "auto"
    try:
        return float(text)
    except ValueError:
        raise InvalidParameterError(f"--filter {text!r}: give auto, none or a cut-off in Hz") \
            from None


def _skeleton(args: argparse.Namespace):
    from shoulder_mj.model.skeleton import Skeleton

    return Skeleton(model_from_args(args))


def cmd_motion(args: argparse.Namespace) -> None:
    from shoulder_mj.io.figures import plot_coordinates
    from shoulder_mj.kinematics.motion import write_motion
    from shoulder_mj.kinematics.motion_spec import motion_from_spec
    from shoulder_mj.kinematics.rhythm import preset_motion

    if (args.preset is None) == (args.spec is None):
        raise InvalidParameterError("give a PRESET or --spec FILE (one of them)")
    skeleton = _skeleton(args)
    if args.spec:
        motion = motion_from_spec(args.spec, skeleton, args.duration, args.samples)
    else:
        motion = preset_motion(args.preset, args.duration or 3.0, args.samples or 151,
                               skeleton=skeleton)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_motion(out, motion)
    print(f"wrote {out}: {motion.time.size} samples over {motion.time[-1]:.3g} s "
          "(radians, inDegrees=no)")
    print(f"wrote {plot_coordinates(motion, out.with_suffix('.png'))}")


def _holds(items: list[str] | None) -> dict[str, float]:
    """--hold coordinate=DEG items -> {coordinate: rad}."""
    out = {}
    for item in items or []:
        name, _, value = item.partition("=")
        try:
            out[name.strip()] = math.radians(float(value))
        except ValueError:
            raise InvalidParameterError(f"--hold {item!r}: give coordinate=degrees, e.g. "
                                        "elbow_flexion=90") from None
    return out


def cmd_ik(args: argparse.Namespace) -> None:
    import numpy as np

    from shoulder_mj.io.figures import plot_coordinates
    from shoulder_mj.kinematics.multisegment_ik import humerothoracic_elevation
    from shoulder_mj.kinematics.reconstruction import reconstruct, reconstruction_warnings
    from shoulder_mj.kinematics.motion import write_motion
    from shoulder_mj.io.markers import marker_definitions, read_marker_mapping, read_markers
    from shoulder_mj.kinematics.rhythm import clavicle_axial_rotation
    from shoulder_mj.model.skeleton import Skeleton
    from shoulder_mj.io.storage import Storage, write_storage

    spare_imports_from_collector()
    model, subject = model_and_subject(args)
    humerus = subject.gh_estimate if subject is not None else None
    mapping = read_marker_mapping(args.mapping) if args.mapping else None
    markers = read_markers(args.markers, mapping)
    for name, gaps in markers.gaps().items():
        if gaps:
            runs = ", ".join(f"{g.first_frame}-{g.last_frame}" for g in gaps)
            print(f"gaps: {name} missing in frames {runs} "
                  f"({sum(g.n_frames for g in gaps)} frames)", file=sys.stderr)
    report = [f"shoulder_mj ik report: {args.markers}", ""]
    weights = None
    if args.weights:
        from shoulder_mj.kinematics.multisegment_ik import IK_LANDMARKS
        from shoulder_mj.kinematics.motion_capture import read_weights

        weights = read_weights(args.weights, (*IK_LANDMARKS, *marker_definitions(markers.names,
                                                                                 mapping)))
    out = Path(args.out)
    clean = _cleaned(args, markers, mapping)  # one residual analysis for the fit and the IK
    fit = None
    if args.scale == "auto":
        from shoulder_mj.kinematics.subject_fit import fit_subject

        if args.subject:
            raise InvalidParameterError("--scale auto fits the subject to the markers; "
                                        "--subject gives one: use one of them")
        # the markers checked, gaps filled and low-passed first: the fit sees what the IK sees
        fit = fit_subject(model, clean.trajectories, mapping, weights,
                          source=str(args.markers))
        model = fit.scaling.model
        for line in fit.summary():
            print(f"scaling: {line.strip()}")
        report += ["scaling: per-segment factors from the marker distances, the clavicle, "
                   "scapula and ribcage fitted to the trial (shoulder_mj.kinematics.subject_fit)",
                   *fit.summary(), ""]
    skeleton = Skeleton(model)
    prepared = _prepared(args, clean, skeleton, mapping,
                         humerus.distances if humerus is not None else None)
    report.append("markers used: " + ", ".join(
        name if d == {name: 1.0} else f"{name} = " + " + ".join(f"{w:g} {c}" for c, w in d.items())
        for name, d in prepared.definitions.items() if name not in prepared.estimated))
    report.append(f"thorax pose from: {', '.join(prepared.pose.markers)}")
    if prepared.estimated:
        report.append(f"estimated: {', '.join(prepared.estimated)}")
    if prepared.cutoffs is not None:
        report.append("low-pass cut-off [Hz] per marker (x, y, z):")
        report += [f"  {name:10s} " + " ".join(f"{c:6.2f}" for c in cutoffs)
                   for name, cutoffs in zip(prepared.thorax.names, prepared.cutoffs)]
    if prepared.humerus_distances is not None:
        line = ("GH from the tracked scapula on the humerus circle at GH-EM, GH-EL " + ", ".join(
            f"{1e3 * d:.1f}" for d in prepared.humerus_distances) + " mm: " + (
            f"the subject's (--subject {args.subject}, measured on {humerus.trial})"
            if humerus is not None else "this trial's mean distances"))
        print(line)
        report.append(line)
    if prepared.estimate is not None:
        print(prepared.estimate.summary())
        report.append(prepared.estimate.summary())
    if prepared.gh_estimate is not None and "GH" not in prepared.estimated:
        distance = 1e3 * np.linalg.norm(prepared.gh_estimate - prepared.landmarks["GH"], axis=1)
        line = (f"GH measured; estimated without it ({args.gh_estimator}): distance to the "
                f"marker mean {distance.mean():.1f} mm, max {distance.max():.1f} mm")
        print(line)
        report.append(line)
    rotation = None
    if args.clavicle_rotation == "rhythm":
        rotation = clavicle_axial_rotation(skeleton, humerothoracic_elevation(
            prepared.landmarks, skeleton))
    reconstruction = reconstruct(prepared, skeleton, weights=weights,
                                 clavicle_axial_rotation=rotation, hold=_holds(args.hold),
                                 scapula_prior=args.scapula_prior,
                                 sensitivity_sigma=args.sensitivity, progress=progress_bar("ik"))
    result, bands = reconstruction.result, reconstruction.bands
    for name, value in reconstruction.held.items():
        report.append(f"held (no marker sees it): {name} = {np.degrees(value):g}°")
    out.parent.mkdir(parents=True, exist_ok=True)
    motion = result.motion(skeleton, args.smooth, args.smooth_derivatives)
    write_motion(out, motion, name="shoulder_mj ik")
    if fit is not None:
        from shoulder_mj.kinematics.subject_fit import with_measured_humerus
        from shoulder_mj.model.subject import write_subject

        subject_path = write_subject(out.with_name(out.stem + "_subject.toml"),
                                     with_measured_humerus(fit.subject, prepared,
                                                           str(args.markers)), (
            f"The subject of {args.markers}, fitted by `shoulder-mj ik --scale auto`\n"
            f"(scales {'the model ' + args.model if args.model else 'the generic model'}): give "
            f"it to every command as --subject {out.stem}_subject.toml"))
        report.append(f"subject model: {subject_path.name} (--subject of every command)")
    labels = (*prepared.pose.markers, *result.markers)
    residuals = out.with_name(out.stem + "_residuals.sto")
    write_storage(residuals, Storage(("time", *labels), np.column_stack(
        [result.time, prepared.pose.residuals, result.residuals]), False,
        "shoulder_mj ik marker residuals", {"units": "m (distance model - marker)"}))
    smooth = args.smooth if args.smooth is not None else DEFAULT_CUTOFF
    derivatives = (args.smooth_derivatives if args.smooth_derivatives is not None
                   else min(smooth, DERIVATIVE_CUTOFF))
    report.append("q smoothed: " + (f"zero-phase Butterworth, {smooth:g} Hz" if smooth else "no")
                  + "; speeds and accelerations from q " + (f"smoothed at {derivatives:g} Hz"
                                                            if derivatives else "unsmoothed"))
    report += ["", "residual per marker [mm]: rms, max", *(
        f"  {name:10s} {1e3 * np.sqrt(np.mean(r**2)):7.2f} {1e3 * r.max():7.2f}"
        for name, r in zip(labels, np.column_stack([prepared.pose.residuals,
                                                    result.residuals]).T))]
    measured = [c for c in ("AA", "TS", "AI") if c in prepared.landmarks
                and c not in prepared.estimated]
    if len(measured) == 3:
        from shoulder_mj.kinematics.reconstruction import scapula_turn_error

        turn = np.degrees(scapula_turn_error(skeleton, result.q, prepared.landmarks))
        report.append(f"scapula turn from the measured AA-TS-AI triangle [deg]: rms "
                      f"{np.sqrt(np.mean(turn**2)):.2f}, max {turn.max():.2f}")
    warnings = reconstruction_warnings(prepared, reconstruction, skeleton)
    report += ["", f"warnings: {len(warnings)}", *(f"  {w}" for w in warnings)]
    for line in warnings:
        print(f"ik: {line}", file=sys.stderr)
    report_path = out.with_name(out.stem + "_report.txt")
    report_path.write_text("\n".join(report) + "\n")
    print(f"wrote {out} ({result.time.size} frames, radians, inDegrees=no; "
          f"{int((~result.converged).sum())} frames not converged)")
    print(f"wrote {residuals}: rms marker residual mean "
          f"{1e3 * np.sqrt(np.mean(result.residuals**2, axis=1)).mean():.2f} mm; "
          f"max |Φ| {result.constraint.max():.1e}; {result.iterations.mean():.1f} iterations "
          "per frame")
    print(f"wrote {report_path} ({len(warnings)} warnings)")
    if fit is not None:
        print(f"wrote {subject_path}: the fitted subject (--subject {subject_path} for analyze, "
              "simulate, view, export, ik)")
    if args.landmarks_out:
        write_landmarks(args.landmarks_out, skeleton, result.q, prepared, markers.units)
        print(f"wrote {args.landmarks_out} (the model's {len(skeleton.model.landmarks)} "
              f"landmarks, lab frame, {markers.units})")
    if bands is not None:
        path = out.with_name(out.stem + "_sensitivity.sto")
        columns = [f"{c}_{side}" for side in ("lower", "upper") for c in COORDINATES]
        write_storage(path, Storage(("time", *columns), np.column_stack(
            [result.time, result.q - bands, result.q + bands]), False,
            "shoulder_mj ik sensitivity", {"sigma_m": repr(args.sensitivity),
                                           "units": "rad (q -/+ 1 sigma, Eq 4.8)"}))
        print(f"wrote {path}: ±1σ bands for σ = {1e3 * args.sensitivity:g} mm per marker "
              "coordinate")
    if not args.no_plots:
        print(f"wrote {plot_coordinates(motion, out.with_suffix('.png'), bands)}")


def _cleaned(args: argparse.Namespace, markers, mapping):
    """``clean_markers`` with the options of `ik` (--filter, --max-gap); a marker problem
    names the file."""
    from shoulder_mj.kinematics.reconstruction import check_cutoff, clean_markers

    cutoff = _cutoff(args.filter)
    check_cutoff(cutoff)  # an option error, not the file's
    try:
        return clean_markers(markers, mapping, cutoff, args.max_gap)
    except InvalidParameterError as exc:
        raise InputFileError(f"{args.markers}: {exc}") from None


def _prepared(args: argparse.Namespace, clean, skeleton, mapping, humerus_distances=None):
    """``prepare_markers`` of the cleaned markers with the options of `ik` (and the subject's
    GH-EM, GH-EL distances [m] when given); a marker problem names the file."""
    from shoulder_mj.kinematics.reconstruction import prepare_markers

    try:
        return prepare_markers(clean, skeleton, mapping=mapping, gh_estimator=args.gh_estimator,
                               humerus_distances=humerus_distances)
    except InvalidParameterError as exc:
        raise InputFileError(f"{args.markers}: {exc}") from None


def write_landmarks(path: str | Path, skeleton, q: np.ndarray, prepared, units: str) -> None:
    """The model's landmarks (all codes) at every reconstructed posture q (n, 11), carried into
    the laboratory frame by the thorax pose, as a TRC in ``units``."""
    from dataclasses import replace

    import numpy as np

    from shoulder_mj.io.markers import write_trc

    codes = tuple(skeleton.model.landmarks)
    thorax = np.array([list(skeleton.landmark_positions(qi, codes).values()) for qi in q])
    write_trc(path, replace(prepared.thorax, names=codes,
                            positions=prepared.pose.to_lab(thorax)), units)


def register(subparsers) -> None:
    """Add `motion` and `ik` to the `shoulder-mj` sub-commands."""
    p = subparsers.add_parser("motion", help="generate a feasible motion (.mot): a preset with "
                              "the scapulohumeral rhythm, or a TOML specification")
    p.add_argument("preset", nargs="?", choices=tuple(PRESETS), help="; ".join(
        f"{preset.name}: {preset.description}" for preset in PRESETS.values()))
    p.add_argument("--spec", help="TOML motion specification (docs/kinematics.md)")
    p.add_argument("--duration", type=number(low=0, open_low=True),
                   help="duration [s] (default 3)")
    p.add_argument("--samples", type=number(int, low=2), help="number of samples (default 151)")
    p.add_argument("--out", required=True, help="output .mot file")
    add_model_options(p)
    p.set_defaults(func=cmd_motion, outputs=(("out", "file"),))

    p = subparsers.add_parser("ik", help="reconstruct a motion from markers (.trc/.c3d) by "
                              "multi-segment optimisation, estimating GH, TS, AI")
    p.add_argument("markers", help="marker file (.trc or .c3d)")
    p.add_argument("--out", required=True, help="output .mot file")
    p.add_argument("--landmarks-out", help="write the model's reconstructed landmarks (all "
                   "21 codes, .trc, lab frame, the input's units)")
    p.add_argument("--weights", help="TOML [weights] landmark = weight (default 1)")
    p.add_argument("--filter", default="auto",
                   help="low-pass: auto (residual analysis), a cut-off in Hz, or none")
    p.add_argument("--sensitivity", type=number(low=0, open_low=True), metavar="SIGMA",
                   help="write ±1σ joint-angle bands for a marker uncertainty SIGMA [m]")
    p.add_argument("--mapping", help="TOML [markers]: lab label = landmark code, or = { CODE = "
                   "weight, ... } for a weighted combination (examples/marker_sets/)")
    p.add_argument("--scale", choices=("none", "auto"), default="none",
                   help="auto: fit the subject to the markers first (segment factors, clavicle, "
                   "ribcage; docs/real_subject.md) and write it as OUT_subject.toml, which "
                   "--subject of every command reads")
    p.add_argument("--hold", action="append", metavar="COORDINATE=DEG",
                   help="value of a coordinate no marker sees (default 0, the rest posture), "
                   "e.g. elbow_flexion=90; repeatable")
    p.add_argument("--scapula-prior", type=number(low=0), default=0.0, metavar="LAMBDA",
                   help="weight [m²/rad²] pulling the girdle towards the rhythm at the "
                   "measured elevation (default 0: none), for a poorly observed scapula")
    p.add_argument("--smooth", type=number(low=0), metavar="HZ",
                   help=f"low-pass cut-off for q (default {DEFAULT_CUTOFF:g} Hz; 0: none)")
    p.add_argument("--smooth-derivatives", type=number(low=0), metavar="HZ",
                   help="low-pass cut-off of the q differentiated for the speeds and "
                   f"accelerations (default the lower of --smooth and {DERIVATIVE_CUTOFF:g} Hz; "
                   "0: none)")
    p.add_argument("--no-plots", action="store_true",
                   help="skip the figure of the coordinates (OUT.png)")
    p.add_argument("--max-gap", type=number(int, low=0), default=10,
                   help="longest marker gap filled by a spline [frames] (default 10)")
    p.add_argument("--gh-estimator", choices=GH_ESTIMATORS, default=GH_ESTIMATORS[0],
                   help="GH without a GH marker: trial-model (default; the whole trial and "
                   "model, benchmarks/README_kinematics.md) or per-frame (Eq 4.3-4.5); with a "
                   "GH marker the estimate is only compared with it")
    p.add_argument("--clavicle-rotation", choices=CLAVICLE_ROTATIONS,
                   default=CLAVICLE_ROTATIONS[0],
                   help="sc_axial_rotation, which no marker sees: the Ludewig rhythm at the "
                   "measured humerothoracic elevation (default) or 0")
    add_model_options(p)
    p.set_defaults(func=cmd_ik, outputs=(("out", "file"), ("landmarks_out", "file")))
