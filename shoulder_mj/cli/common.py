"""Options every analysis command shares: the model (data file, optionally scaled to a subject)
and the motion (a preset name or a .mot file)."""

from __future__ import annotations

import argparse
import gc
import math
from collections.abc import Callable
from pathlib import Path

from shoulder_mj.errors import InputFileError


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (exit code 2), naming the option."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} "
                     f"(see {self.prog} --help)\n")


def number(kind: type = float, low: float | None = None, high: float | None = None,
           open_low: bool = False) -> Callable[[str], float | int]:
    """An argparse type: a finite `kind` (int or float) in [low, high] ((low, high] when
    open_low); a value outside is a usage error naming the option."""
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            kind_name = "an integer" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"{text!r} is not {kind_name}") from None
        if not math.isfinite(value) or (low is not None and (value <= low if open_low
                                                             else value < low)) \
                or (high is not None and value > high):
            bounds = (f"> {low:g}" if open_low else f">= {low:g}") if low is not None else ""
            if high is not None:
                bounds = f"in {low:g}..{high:g}" if low is not None else f"<= {high:g}"
            raise argparse.ArgumentTypeError(f"{text!r}: need a finite number"
                                             + (f" {bounds}" if bounds else ""))
        return value
    parse.__name__ = kind.__name__  # argparse names the type in its messages
    return parse


EXIT_INTERRUPTED = 130
"""Exit code of a command stopped by Ctrl-C (128 + SIGINT, as a shell reports it)."""


def spare_imports_from_collector() -> None:
    """Keep the objects alive now, after a command's imports (some 200 000: numpy, scipy,
    Pinocchio, numba, their modules), out of the cyclic garbage collector's full collections
    until the command ends (``gc.freeze``; ``main`` unfreezes them): each full collection
    during the command would otherwise walk them all, 0.06 s of `ik`'s 1.2 s."""
    gc.freeze()


strings_per_group = number(int, 1, 20)
"""--strings: strings per muscle group, 1..20 (model.MAX_STRINGS)."""


def add_model_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", help="model data file (default: the built-in generic model)")
    parser.add_argument("--subject", help="subject.toml: scale the model to this subject first "
                        "(docs/scaling.md)")


def add_format_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--format", default="urdf,mjcf",
                        help="comma-separated model formats: urdf, mjcf, osim (OpenSim 4; "
                        "docs/opensim.md); default urdf,mjcf")


def export_formats(args: argparse.Namespace) -> tuple[str, ...]:
    """The --format list (checked by export_model)."""
    return tuple(f.strip() for f in args.format.split(",") if f.strip())


def model_from_args(args: argparse.Namespace):
    """The model of --model, scaled to --subject when given (SPEC §3)."""
    return model_and_subject(args)[0]


def model_and_subject(args: argparse.Namespace):
    """The model of ``model_from_args`` and the --subject it was scaled to (None without)."""
    from shoulder_mj.model.definition import load_model

    model = load_model(getattr(args, "model", None))
    path = getattr(args, "subject", None)
    if not path:
        return model, None
    from shoulder_mj.kinematics.scaling import scale_model
    from shoulder_mj.model.subject import read_subject

    subject = read_subject(path, model)
    return scale_model(model, subject), subject


def motion_from_argument(text: str, skeleton, duration: float | None = None,
                         samples: int | None = None):
    """A preset name (shoulder_mj.kinematics.rhythm.PRESETS) or the path of a .mot motion file."""
    from shoulder_mj.kinematics.motion import read_motion
    from shoulder_mj.kinematics.rhythm import PRESETS, preset_motion

    if text in PRESETS:
        return preset_motion(text, duration or 3.0, samples or 151, skeleton=skeleton)
    path = Path(text)
    if not path.is_file():
        raise InputFileError(f"{text}: neither a motion preset ({', '.join(PRESETS)}) nor a "
                             "motion file")
    return read_motion(path, skeleton)
