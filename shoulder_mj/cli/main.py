"""The command line: `shoulder-mj <command>`. The model commands (export, moment-arms, view,
demo) and `emg` are here; each other area registers its own from `cli/<area>.py`. The parser
knows every command and option without importing a numerical library (`shoulder-mj --help`
starts fast): a command's modules are imported when it runs."""

from __future__ import annotations

import argparse
import gc
import io
import json
import math
import sys
import time
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path
from typing import TYPE_CHECKING

from shoulder_mj.cli import (batch as cli_batch, kinematics as cli_kinematics,
                             loadsharing as cli_loadsharing, scaling as cli_scaling,
                             simulate as cli_simulate, study as cli_study)
from shoulder_mj.cli.common import (EXIT_INTERRUPTED, OneLineParser, add_format_option,
                                    add_model_options, export_formats, model_from_args,
                                    motion_from_argument, number, strings_per_group)
from shoulder_mj.errors import ShoulderModelError
from shoulder_mj.names import COORDINATES, EMG_MUSCLES
from shoulder_mj.io.run_files import Output, PathRewriter, StagedRun
from shoulder_mj.workflows.runner import CaseError

if TYPE_CHECKING:
    import numpy as np


def _model(args):
    return model_from_args(args)


def _string_counts(args) -> dict[str, int] | int | None:
    from shoulder_mj.model.definition import read_string_counts

    if getattr(args, "strings_file", None):
        return read_string_counts(args.strings_file)
    return getattr(args, "strings", None)


def cmd_export(args) -> None:
    from shoulder_mj.export import export_model

    mesh_dir = None if args.mesh_dir == "none" else args.mesh_dir
    for path in export_model(_model(args), args.out, _string_counts(args), export_formats(args),
                             mesh_dir=mesh_dir).values():
        print(path)


def _posture(args) -> np.ndarray:
    """--posture rest | a TOML file of coordinate = degrees."""
    import numpy as np

    from shoulder_mj.kinematics.motion import read_posture

    if args.posture in (None, "rest"):
        return np.zeros(len(COORDINATES))
    return read_posture(args.posture, _model(args))


def _exported(args, out: Path) -> Path:
    from shoulder_mj.export import MJCF_FILE, export_model

    return export_model(_model(args), out, _string_counts(args))[MJCF_FILE]


def cmd_view(args) -> None:
    """A still of a posture (checked: Φ and ranges) or the animation of a motion with its
    forces; a self-contained page with --html, else served live (docs/views.md)."""
    import tempfile

    from shoulder_mj.view.animation import animate
    from shoulder_mj.export import MJCF_FILE, MJCF_GH6_FILE, export_model
    from shoulder_mj.model.skeleton import Skeleton
    from shoulder_mj.view.viz import posture_report, scene_from_files, view

    model = _model(args)
    with tempfile.TemporaryDirectory() as folder:  # --html writes only the page
        files = export_model(model, folder, _string_counts(args), formats=("mjcf",))
        if args.motion:
            scene = scene_from_files(model, args.motion, args.forces,
                                     args.reaction or args.contact, args.hht)
            mjcf = files[MJCF_GH6_FILE if args.hht else MJCF_FILE]
            shown = animate(mjcf, scene, magnify=args.magnify, live=args.html is None,
                            bones=args.bones)
            if args.html:
                shown.save_html(args.html)
        else:
            feasible, line = posture_report(Skeleton(model), _posture(args))
            print(line, file=sys.stdout if feasible else sys.stderr)
            shown = view(files[MJCF_FILE], _posture(args), args.html, bones=args.bones)
    if args.html:
        print(args.html)
        return
    try:
        print(f"meshcat is serving the view at {shown.url()}", flush=True)
        if sys.stdin is not None and sys.stdin.isatty():
            input("press Enter to stop\n")
        else:
            print("no terminal: serving until interrupted (Ctrl-C)", flush=True)
            while True:
                time.sleep(3600)
    except KeyboardInterrupt:  # the way to stop a live view
        print("stopped")
    finally:
        shown.close()


def cmd_moment_arms(args) -> None:
    import numpy as np

    from shoulder_mj.model.muscle_paths import MusclePaths, sweep
    from shoulder_mj.io.figures import plot_moment_arms

    out = Path(args.out)
    paths = MusclePaths.from_file(_exported(args, out))
    result = sweep(paths, args.muscle, args.coordinate, np.radians(args.start),
                   np.radians(args.stop), args.steps, _posture(args))
    if args.json:
        print(json.dumps({
            "muscle": result.muscle, "coordinate": result.coordinate,
            "angles_deg": np.degrees(result.angles).round(6).tolist(),
            "strings": list(result.strings),
            "moment_arms_mm": (result.moment_arms * 1e3).round(4).tolist(),
            "excursion_moment_arms_mm": (result.excursion_moment_arms * 1e3).round(4).tolist(),
            "lengths_m": result.lengths.round(6).tolist(),
            "group_mean_mm": (result.group_mean * 1e3).round(4).tolist(),
            "largest_jump_mm": round(result.largest_jump * 1e3, 4)}))
    else:
        print(f"{args.muscle} about {args.coordinate} (mm; group mean, per string)")
        for k, angle in enumerate(np.degrees(result.angles)):
            per = " ".join(f"{v * 1e3:7.2f}" for v in result.moment_arms[k])
            print(f"{angle:8.2f}°  {result.group_mean[k] * 1e3:7.2f} | {per}")
        print(f"largest jump between successive postures: {result.largest_jump * 1e3:.2f} mm")
    print(plot_moment_arms(result, out / f"moment_arms_{args.muscle}_{args.coordinate}.png"),
          file=sys.stderr)


def cmd_demo(args) -> None:
    """The main job: export, summary, browser view, and the scapular-plane abduction with SLS
    (joint reaction force plot)."""
    import numpy as np

    from shoulder_mj.export import export_model
    from shoulder_mj.dynamics.loadsharing import LoadSharing
    from shoulder_mj.model.muscle_paths import MusclePaths
    from shoulder_mj.kinematics.rhythm import preset_motion
    from shoulder_mj.model.skeleton import Skeleton
    from shoulder_mj.model.summary import model_summary
    from shoulder_mj.view.viz import scene_of_analysis, view, write_run_pages

    out = Path(args.out)
    model = _model(args)
    paths = export_model(model, out, _string_counts(args))
    print(model_summary(model, model.string_counts(_string_counts(args))))
    for path in paths.values():
        print(f"wrote {path}")
    view(paths["shoulder_elbow.xml"], np.zeros(len(COORDINATES)), out / "view.html",
         title="generic model at rest")
    print(f"wrote {out / 'view.html'}")
    skeleton = Skeleton(model)
    motion = preset_motion("scapular-abduction", skeleton=skeleton)
    sharing = LoadSharing(model, MusclePaths.from_file(paths["shoulder_elbow.xml"]), skeleton)
    result = sharing.sls(motion.time, motion.q, motion.qdot, motion.qddot)
    abduction = out / "abduction"
    files = result.write(abduction)
    s = result.summary()
    title = "scapular-plane abduction 0-150°, SLS, no load"
    files.update(write_run_pages(abduction, paths["shoulder_elbow.xml"],
                                 scene_of_analysis(result, model, title), title,
                                 {"motion": "scapular-abduction", "method": "SLS"}, s, files,
                                 lambda: result.plot(abduction)))
    print(f"scapular-plane abduction 0-150° (SLS, {s['frames']} frames): peak GH joint reaction "
          f"{s['jrf_peak_n']:.0f} N ({100 * s['jrf_peak_bw']:.0f} % BW) at "
          f"{s['jrf_peak_elevation_deg']:.0f}° elevation; stability ratio "
          f"{s['stability_ratio_min']:.2f}..{s['stability_ratio_max']:.2f}")
    for path in files.values():
        print(f"wrote {path}")


def cmd_emg_process(args) -> None:
    from shoulder_mj.io.emg import process_emg_files

    storage = process_emg_files([Path(p) for p in args.raw],
                                None if args.mvc is None else Path(args.mvc), Path(args.map),
                                Path(args.out), highpass_hz=args.highpass_hz,
                                lowpass_hz=args.lowpass_hz,
                                peak_over=[Path(p) for p in args.peak_over or ()])
    print(f"wrote {args.out} (normalised by the {storage.metadata['normalisation']})")


def cmd_emg_synthetic(args) -> None:
    from shoulder_mj.workflows.analysis import analyze
    from shoulder_mj.export import export_model
    from shoulder_mj.model.skeleton import Skeleton
    from shoulder_mj.io.storage import write_storage
    from shoulder_mj.workflows.synthetic_emg import synthetic_emg

    model = _model(args)
    skeleton = Skeleton(model)
    motion = motion_from_argument(args.motion, skeleton)
    out = Path(args.out)
    export_model(model, out.parent / f"{out.stem}_model", args.strings)
    analysis = analyze(model, motion, load_kg=args.load_kg, strings=args.strings)
    write_storage(out, synthetic_emg(analysis, co_contraction=args.co_contraction,
                                     noise=args.noise, seed=args.seed))
    print(f"wrote {out} (SYNTHETIC excitations of {len(EMG_MUSCLES)} muscles, not a measurement)")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="shoulder-mj", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    def with_model(p):
        add_model_options(p)
        group = p.add_mutually_exclusive_group()
        group.add_argument("--strings", type=strings_per_group,
                           help="strings per muscle group (1..20)")
        group.add_argument("--strings-file", help="TOML: group = n strings (others: default)")
        return p

    p = with_model(sub.add_parser("export", help="write URDF, MJCF (3-DOF, 6-DOF GH, MuJoCo "
                                  "muscles), scene.xml and the bone meshes, and OpenSim (.osim) "
                                  "on request"))
    p.add_argument("--out", required=True)
    add_format_option(p)
    p.add_argument("--mesh-dir", default="meshes",
                   help="bone-mesh folder relative to the files (copied there when inside "
                        "--out; 'none': no meshes; the committed assets use ../meshes)")
    p.set_defaults(func=cmd_export, outputs=(("out", "folder"),))

    p = with_model(sub.add_parser("view", help="show a posture or animate a motion and its "
                                  "forces in the browser (meshcat)"))
    p.add_argument("--posture", default="rest", help="'rest' or a TOML of coordinate = degrees")
    p.add_argument("--motion", help="animate a .mot/.sto with the 11 coordinates (motion, ik, "
                   "analyze muscle_forces.sto)")
    p.add_argument("--forces", help="string tensions (analyze/simulate muscle_forces.sto): "
                   "strings coloured by tension / F_max")
    p.add_argument("--reaction", help="GH reaction (analyze joint_reaction.sto): an arrow")
    p.add_argument("--contact", help="contact force (simulate contact.sto): an arrow")
    p.add_argument("--hht", help="humeral head translation (simulate hht.sto): six-DOF model")
    p.add_argument("--magnify", type=float, default=1.0,
                   help="multiply the drawn head translation (default 1)")
    p.add_argument("--bones", choices=("auto", "mesh", "stick"), default="auto",
                   help="bone meshes, or the stick figure of capsules between landmarks "
                   "(auto: meshes where the model files have them)")
    p.add_argument("--html", help="write a self-contained HTML file instead of serving")
    p.set_defaults(func=cmd_view, outputs=(("html", "file"),))

    p = with_model(sub.add_parser("moment-arms", help="moment arms and lengths over a sweep"))
    p.add_argument("--muscle", required=True)
    p.add_argument("--coordinate", default="gh_elevation", choices=COORDINATES)
    p.add_argument("--from", dest="start", type=number(), default=0.0, help="degrees")
    p.add_argument("--to", dest="stop", type=number(), default=90.0, help="degrees")
    p.add_argument("--steps", type=number(int, low=2), default=91)
    p.add_argument("--posture", default="rest", help="'rest' or a TOML of coordinate = degrees")
    p.add_argument("--json", action="store_true")
    p.add_argument("--out", default="out/moment_arms", help="folder for the model and plot")
    p.set_defaults(func=cmd_moment_arms, outputs=(("out", "folder"),))

    p = with_model(sub.add_parser("demo", help="export, summarise and write the HTML view"))
    p.add_argument("--out", default="out/demo")
    p.set_defaults(func=cmd_demo, outputs=(("out", "folder"),))

    emg = sub.add_parser("emg", help="EMG processing").add_subparsers(dest="emg_command",
                                                                        required=True)
    p = emg.add_parser("process", help="raw EMG -> normalised excitations (.sto)")
    p.add_argument("raw", nargs="+", help="raw EMG trials (C3D, CSV, .sto or Noraxon .exp)"
                   "; several are averaged")
    norm = p.add_mutually_exclusive_group(required=True)
    norm.add_argument("--mvc", help="MVC trial: 1 is its envelope's maximum")
    norm.add_argument("--peak-over", nargs="+", metavar="TRIAL",
                      help="no MVC: 1 is each channel's peak envelope over these trials of the "
                      "subject and the raw ones")
    p.add_argument("--map", required=True, help="TOML channel -> muscle group mapping")
    p.add_argument("--highpass-hz", type=number(low=0, open_low=True), default=30.0)
    p.add_argument("--lowpass-hz", type=number(low=0, open_low=True), default=None,
                   help="envelope cut-off (default: Winter residual analysis per channel)")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_emg_process, outputs=(("out", "file"),))
    p = emg.add_parser("synthetic", help="SYNTHETIC excitations of the 15 EMG muscles from an SLS "
                       "solution plus co-contraction and noise, to demonstrate EALS")
    p.add_argument("--motion", required=True, help="a preset or a motion .mot")
    p.add_argument("--load-kg", type=number(low=0), default=0.0, help="mass in the hand [kg]")
    p.add_argument("--co-contraction", type=number(low=0, high=0.5), default=0.05,
                   help="activation floor added to every muscle (0..0.5)")
    p.add_argument("--noise", type=number(low=0), default=0.02, help="noise level, fraction of MVC")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--strings", type=strings_per_group, help="strings per muscle group (1..20)")
    add_model_options(p)
    p.add_argument("--out", required=True, help="excitations .sto")
    p.set_defaults(func=cmd_emg_synthetic, outputs=(("out", "file"),))

    for area in (cli_kinematics, cli_scaling, cli_loadsharing, cli_study, cli_simulate,
                 cli_batch):
        area.register(sub)
    return parser


def _staged_run(args, argv: list[str]):
    """The StagedRun of the command's output options (set_defaults(outputs=...)), with those
    options of `args` pointed at their staged paths."""
    given = [(name, kind) for name, kind in getattr(args, "outputs", ())
             if getattr(args, name) is not None]
    run = StagedRun([Output(f"--{name.replace('_', '-')}", Path(getattr(args, name)), kind)
                     for name, kind in given], ["shoulder-mj", *argv])
    for k, (name, _) in enumerate(given):
        setattr(args, name, str(run.staged(k)))
    return run


INTERRUPTED = "shoulder-mj: interrupted; no output written (earlier results unchanged)"
REPEATED_CTRL_C_S = 1.0
"""[s] Ctrl-Cs this soon after the one that stops a command are ignored: the command is stopping
(its cleanup takes milliseconds), and a batch worker gets two at once, the terminal's to the whole
process group and the batch's own. A later one stops it again (an extension that turned the first
into an error which its caller swallowed, e.g. an optional import)."""


class _InterruptWatch:
    """Ctrl-C raises KeyboardInterrupt as usual and is remembered, so that an error an extension
    module made of it (a C import or callback interrupted) still ends as an interruption; the
    Ctrl-Cs within REPEATED_CTRL_C_S after it are ignored."""

    def __init__(self) -> None:
        self.received_at = -math.inf  # [s] time.monotonic() of the last Ctrl-C that stopped it
        self.previous = None

    @property
    def received(self) -> bool:
        return self.received_at > -math.inf

    def _handler(self, signum, frame) -> None:
        now = time.monotonic()
        if now - self.received_at < REPEATED_CTRL_C_S:
            return  # stopping already: it must not cut the cleanup short
        self.received_at = now
        raise KeyboardInterrupt

    def __enter__(self) -> _InterruptWatch:
        import signal

        try:
            self.previous = signal.signal(signal.SIGINT, self._handler)
        except ValueError:  # not the main thread: Python's own handling
            self.previous = None
        return self

    def __exit__(self, *exc) -> None:
        import signal

        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)


def main(argv: list[str] | None = None) -> int:
    """Run one command; a bad input ends with one line on stderr and exit code 2, Ctrl-C with
    one line and 130, and neither leaves a new or truncated output file (run_files.py); a
    command may return its own exit code (batch: 1 when a case failed)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # a usage error (one line, OneLineParser) or --help
        return int(exc.code or 0)
    run = None
    interrupted = _InterruptWatch()
    with interrupted:  # to the end of the cleanup: a second Ctrl-C must not skip it
        try:
            run = _staged_run(args, argv)
            with redirect_stdout(PathRewriter(sys.stdout, run)), \
                    redirect_stderr(PathRewriter(sys.stderr, run)):
                code = args.func(args) or 0
            run.commit()
        except ShoulderModelError as exc:
            message = run.final_text(str(exc)) if run else str(exc)
            print(f"shoulder-mj: error: {' '.join(message.split())}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print(INTERRUPTED, file=sys.stderr)
            return EXIT_INTERRUPTED
        except Exception as exc:
            if interrupted.received:  # Ctrl-C inside an extension's import or call, which made
                print(INTERRUPTED, file=sys.stderr)  # it its own error (e.g. ImportError:
                return EXIT_INTERRUPTED  # initialization failed)
            if not isinstance(exc, OSError):
                raise
            # e.g. the disk filled up while staging: nothing was moved in place
            print(f"shoulder-mj: error: {run.final_text(str(exc)) if run else exc}",
                  file=sys.stderr)
            return 2
        finally:
            if run is not None:
                run.discard()
            gc.unfreeze()  # a command's spare_imports_from_collector ends with it
    return code


def run_commands(commands: list[tuple[str, list[str]]], written: dict[str, str]) -> None:
    """A batch case in its worker process (cli/batch.py): the `written` input files (path:
    text) first, then each step's command line in turn; the first that fails raises CaseError
    naming its step with the command's one-line error."""
    for path, text in written.items():
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(text, encoding="utf-8")
    for step, argv in commands:
        errors = io.StringIO()
        with redirect_stderr(_Tee(sys.stderr, errors)):
            code = main(argv)
        if code == EXIT_INTERRUPTED:
            raise KeyboardInterrupt
        if code:
            lines = [line for line in errors.getvalue().splitlines() if line.strip()]
            raise CaseError(f"{step}: {lines[-1].removeprefix('shoulder-mj: error: ')}"
                            if lines else f"{step}: exit code {code}")


class _Tee(io.TextIOBase):
    """A text stream writing to each of `streams`."""

    def __init__(self, *streams):
        self.streams = streams

    def write(self, text: str) -> int:
        for stream in self.streams:
            stream.write(text)
        return len(text)

    def flush(self) -> None:
        for stream in self.streams:
            stream.flush()


def console() -> int:
    """The `shoulder-mj` program: ``main``; once it has ended interrupted the process exits
    without taking another Ctrl-C (one arriving at exit would add a traceback to its one line)."""
    code = main()
    if code == EXIT_INTERRUPTED:
        import signal

        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return code


if __name__ == "__main__":
    sys.exit(console())
