"""Where `shoulder-mj ik`'s CPU time goes on one real trial (Seth et al. 2019, CC BY 4.0, cite
as ../shared/data/seth2019/README says): the command run in-process (after one untimed run: the
interpreter's start), its stages timed by CPU time (process_time) by wrapping the functions it
calls: reading, gap filling and low-pass with residual analysis (`lowpass_markers`), thorax
pose, GH/TS/AI estimate, the subject fit (`fit_subject`, with its own prepare and IK), the
per-frame solves (`reconstruct`), smoothing (`smooth_motion`), files, report figures, plot.

Run, one core:
    OPENBLAS_NUM_THREADS=1 taskset -c 0 python benchmarks/ik_stages.py TRIAL.trc [ik options]
e.g. `... ABD02.trc --scale auto`, or `... ABD02.trc --subject ABD02_subject.toml`.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import contextlib  # noqa: E402
import importlib  # noqa: E402
import io  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections import defaultdict  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MARKER_SET = ROOT / "examples" / "marker_sets" / "seth2019.toml"
STAGES = (  # (module, function): where the command calls it
    ("shoulder_mj.io.markers", "read_markers"),
    ("shoulder_mj.kinematics.reconstruction", "lowpass_markers"),
    ("shoulder_mj.kinematics.reconstruction", "thorax_pose"),
    ("shoulder_mj.kinematics.reconstruction", "estimated_landmarks"),
    ("shoulder_mj.kinematics.subject_fit", "fit_subject"),
    ("shoulder_mj.kinematics.reconstruction", "reconstruct"),
    ("shoulder_mj.kinematics.multisegment_ik", "smooth_motion"),
    ("shoulder_mj.kinematics.motion", "write_motion"),
    ("shoulder_mj.io.storage", "write_storage"),
    ("shoulder_mj.kinematics.reconstruction", "scapula_turn_error"),
    ("shoulder_mj.kinematics.reconstruction", "reconstruction_warnings"),
    ("shoulder_mj.io.figures", "plot_coordinates"),
)


def main() -> None:
    from shoulder_mj.cli.main import main as cli
    import shoulder_mj.cli.kinematics  # noqa: F401  (the command's imports)
    import shoulder_mj.kinematics.subject_fit  # noqa: F401

    seconds: dict[str, float] = defaultdict(float)
    outer = [0]  # a stage inside another (the fit's own solves) counts once, in the outer

    def wrapped(name: str, function):
        def run(*args, **kwargs):
            outer[0] += 1
            start = time.process_time()
            try:
                return function(*args, **kwargs)
            finally:
                outer[0] -= 1
                if outer[0] == 0:
                    seconds[name] += time.process_time() - start
        return run

    for module, name in STAGES:
        target = importlib.import_module(module)
        setattr(target, name, wrapped(name, getattr(target, name)))
    trial, options = sys.argv[1], sys.argv[2:]
    with tempfile.TemporaryDirectory() as tmp:
        argv = ["ik", trial, "--mapping", str(MARKER_SET), "--weights", str(MARKER_SET),
                "--out", str(Path(tmp) / "out.mot"), *options]
        for run in ("start", "timed"):
            seconds.clear()
            start = time.process_time()
            with contextlib.redirect_stdout(io.StringIO()), \
                    contextlib.redirect_stderr(io.StringIO()):
                code = cli(argv)
            total = time.process_time() - start
            if code:
                raise SystemExit(f"ik exit code {code}")
    from shoulder_mj.io.markers import read_trc

    frames = read_trc(trial).time.size
    print(f"# {Path(trial).name} {' '.join(options)}: {frames} frames, {total:.2f} s CPU "
          f"({frames / total:.0f} frames/s); load average {os.getloadavg()[0]:.1f}")
    print("| stage | CPU [s] | share |")
    print("|---|---|---|")
    for name, value in sorted(seconds.items(), key=lambda item: -item[1]):
        print(f"| {name} | {value:.3f} | {100 * value / total:.0f} % |")
    rest = total - sum(seconds.values())
    print(f"| the rest (model and skeleton, options, report text) | {rest:.3f} | "
          f"{100 * rest / total:.0f} % |")


if __name__ == "__main__":
    main()
