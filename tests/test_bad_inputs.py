"""Bad inputs to every command (issue 10): exit code 2, exactly one line on stderr naming the item,
no traceback, and the earlier good output of the command left byte-identical.

Each case runs `shoulder_mj.cli.main` in-process with tiny settings; a few run as real
subprocesses (console behaviour, Ctrl-C). The list of cases and messages is docs/errors.md.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from shoulder_mj.cli.main import main
from shoulder_mj.io.run_files import RUN_MANIFEST, Output, StagedRun

READ_ONLY = "/sys/shoulder_mj_no_write"  # /sys refuses new entries even to root

# command -> (kind of its output, the argv of a good run writing {out}, or None for a stand-in)
GOOD = {
    "export": ("folder", ["export", "--strings", "1", "--out", "{out}"]),
    "view": ("file", None),
    "moment-arms": ("folder", None),
    "demo": ("folder", None),
    "emg-process": ("file", ["emg", "process", "{d}/trial.csv", "--mvc", "{d}/mvc.csv", "--map",
                             "{d}/map.toml", "--lowpass-hz", "4", "--out", "{out}"]),
    "emg-synthetic": ("file", None),
    "motion": ("file", ["motion", "scapular-abduction", "--samples", "5", "--out", "{out}"]),
    "ik": ("file", None),
    "analyze": ("folder", ["analyze", "--motion", "{d}/good.mot", "--strings", "1",
                           "--no-plots", "--out", "{out}"]),
    "scale": ("folder", ["scale", "{d}/subject.toml", "--strings", "1", "--out", "{out}"]),
    "study": ("folder", None),
    "simulate": ("folder", None),
}
TARGET = {"folder": "result", "file": "result.sto"}

# the start of a good command line per command (the output option comes last)
BASE = {
    "export": ["export", "--strings", "1"],
    "view": ["view"],
    "moment-arms": ["moment-arms", "--muscle", "brachialis", "--steps", "2", "--strings", "1"],
    "demo": ["demo", "--strings", "1"],
    "emg-process": ["emg", "process", "{d}/trial.csv", "--mvc", "{d}/mvc.csv", "--map",
                    "{d}/map.toml", "--lowpass-hz", "4"],
    "emg-synthetic": ["emg", "synthetic", "--motion", "{d}/good.mot", "--strings", "1"],
    "motion": ["motion", "scapular-abduction", "--samples", "5"],
    "ik": ["ik", "{d}/good.trc"],
    "analyze": ["analyze", "--motion", "{d}/good.mot", "--strings", "1", "--no-plots"],
    "scale": ["scale", "{d}/subject.toml", "--strings", "1"],
    "study": ["study", "--parameter", "height", "--values", "1.7", "--samples", "3",
              "--strings", "1"],
    "simulate": ["simulate", "--strings", "1", "--duration", "1"],
}
OUT_OPTION = {"view": "--html"}


def _with_out(command: str, extra: list[str], out: str = "{out}") -> list[str]:
    return [*BASE[command], *extra, OUT_OPTION.get(command, "--out"), out]


# --- the table: (command, argv, text the one line must contain) -------------------------------
CASES: list[tuple[str, list[str], str]] = []

for command, (kind, _) in GOOD.items():  # every bad output path, every command
    other = "{d}/a_file.txt" if kind == "folder" else "{d}"
    CASES += [
        (command, _with_out(command, [], other),
         "is a file; give a folder" if kind == "folder" else "is a folder; give a file name"),
        (command, _with_out(command, [], "{d}/a_file.txt/below"), "a_file.txt is a file"),
        (command, _with_out(command, [], READ_ONLY), "cannot write in /sys"),
    ]
    if kind == "file":
        CASES.append((command, _with_out(command, [], ""), "need a file name"))

MODEL_COMMANDS = ("export", "view", "moment-arms", "demo", "emg-synthetic", "motion", "ik",
                  "analyze", "simulate")
for command in MODEL_COMMANDS:  # --model and --subject of every command that has them
    CASES += [
        (command, _with_out(command, ["--model", "{d}/binary.bin"]), "binary.bin"),
        (command, _with_out(command, ["--model", "{d}/missing.toml"]),
         "missing.toml: model data file not found"),
        (command, _with_out(command, ["--model", "{d}/not_a_model.toml"]), "not_a_model.toml"),
        (command, _with_out(command, ["--subject", "{d}/binary.bin"]), "binary.bin"),
        (command, _with_out(command, ["--subject", "{d}/bad_subject.toml"]), "height_m"),
    ]
for command in ("scale", "study"):
    CASES.append((command, _with_out(command, ["--model", "{d}/binary.bin"]), "binary.bin"))

STRINGS_COMMANDS = ("export", "moment-arms", "demo", "emg-synthetic", "analyze", "scale",
                    "study", "simulate")
for command in STRINGS_COMMANDS:
    CASES += [(command, _with_out(command, ["--strings", value]), "--strings")
              for value in ("0", "21", "two", "1.5")]

for command in ("export", "view", "moment-arms", "demo"):  # strings files
    base = [a for a in BASE[command] if a not in ("--strings", "1")]
    CASES += [(command, [*base, "--strings-file", f"{{d}}/strings_{name}.toml",
                         OUT_OPTION.get(command, "--out"), "{out}"], text)
              for name, text in (("sixty", "deltoid_acromial must be an integer, got 'sixty'"),
                                 ("true", "deltoid_acromial must be an integer, got True"),
                                 ("nan", "deltoid_acromial must be an integer, got nan"),
                                 ("zero", "deltoid_acromial = 0 strings is outside 1..20"),
                                 ("unknown", "unknown muscle group 'deltoid_mid'"))]

for command in ("view", "moment-arms"):  # posture files
    CASES += [(command, _with_out(command, ["--posture", f"{{d}}/posture_{name}.toml"]), text)
              for name, text in (("sixty", "gh_elevation must be a number, got 'sixty'"),
                                 ("true", "gh_elevation must be a number, got True"),
                                 ("nan", "gh_elevation must be finite, got nan"),
                                 ("720", "gh_elevation = 720° is outside its range"),
                                 ("unknown", "unknown coordinate 'gh_elev'"),
                                 ("broken", "posture is not valid TOML"))]
    CASES.append((command, _with_out(command, ["--posture", "{d}/missing.toml"]),
                  "missing.toml: cannot read posture"))

CASES += [  # moment-arms
    ("moment-arms", _with_out("moment-arms", ["--steps", "0"]), "--steps"),
    ("moment-arms", _with_out("moment-arms", ["--from", "nan"]), "--from"),
    ("moment-arms", _with_out("moment-arms", ["--to", "sixty"]), "--to"),
    ("moment-arms", _with_out("moment-arms", ["--muscle", "deltoid_mid"]),
     "unknown muscle 'deltoid_mid'"),
    ("moment-arms", _with_out("moment-arms", ["--coordinate", "gh_elev"]), "--coordinate"),
]

for option, values in (("--samples", ("0", "1", "-3", "x", "2.5")),
                       ("--duration", ("0", "-1", "nan", "inf", "x"))):
    CASES += [("motion", _with_out("motion", [option, v]), option) for v in values]
CASES += [  # motion
    ("motion", ["motion", "--out", "{out}"], "give a PRESET or --spec FILE"),
    ("motion", ["motion", "scapular-abduction", "--spec", "{d}/spec_sixty.toml", "--out", "{out}"],
     "give a PRESET or --spec FILE"),
    ("motion", ["motion", "no-such-preset", "--out", "{out}"], "no-such-preset"),
    ("motion", ["motion", "--spec", "{d}/spec_sixty.toml", "--out", "{out}"],
     "duration_s must be a number"),
    ("motion", ["motion", "--spec", "{d}/spec_unknown.toml", "--out", "{out}"],
     "unknown key 'durations'"),
    ("motion", ["motion", "--spec", "{d}/spec_true.toml", "--out", "{out}"],
     "gh_elevation must be a number, got True"),
    ("motion", ["motion", "--spec", "{d}/spec_preset.toml", "--out", "{out}"],
     "preset 'lift' is unknown"),
    ("motion", ["motion", "--spec", "{d}/missing.toml", "--out", "{out}"], "missing.toml"),
]

IK = [  # ik: marker files and options
    (["{d}/mm_as_m.trc"], "the segment lengths suggest mm"),
    (["{d}/m_as_mm.trc"], "the segment lengths suggest m"),
    (["{d}/num_frames.trc"], "NumFrames is '9' but the file has 5 frames"),
    (["{d}/data_rate.trc"], "DataRate is 50 Hz but the Time column advances 0.01 s"),
    (["{d}/not_a_number.trc"], "line 7, column 4 (IJ y): not a number: 'abc'"),
    (["{d}/units.trc"], "unknown length unit 'inch'"),
    (["{d}/a_file.txt"], "unknown marker file type '.txt'"),
    (["{d}/missing.trc"], "missing.trc: cannot read TRC file"),
    (["{d}/binary.trc"], "binary.trc"),
    (["{d}/good.trc", "--max-gap", "-1"], "--max-gap"),
    (["{d}/good.trc", "--max-gap", "two"], "--max-gap"),
    (["{d}/good.trc", "--filter", "0"], "cutoff 0.0 (ik --filter): give 'auto', None"),
    (["{d}/good.trc", "--filter", "fast"], "--filter 'fast'"),
    (["{d}/good.trc", "--sensitivity", "0"], "--sensitivity"),
    (["{d}/good.trc", "--sensitivity", "nan"], "--sensitivity"),
    (["{d}/good.trc", "--weights", "{d}/weights_negative.toml"], "[weights] AC must be a number"),
    (["{d}/good.trc", "--weights", "{d}/weights_unknown.toml"], "'XX' is not an IK landmark"),
    (["{d}/good.trc", "--mapping", "{d}/mapping_unknown.toml"], "mapping_unknown.toml"),
    (["{d}/good.trc", "--landmarks-out", "{d}"], "--landmarks-out"),
]
CASES += [("ik", ["ik", *argv, "--out", "{out}"], text) for argv, text in IK]

ANALYZE = [  # analyze: motions, loads, EMG
    (["--motion", "{d}/missing.mot"], "missing.mot: neither a motion preset"),
    (["--motion", "{d}/nan_q.mot"], "nan_q.mot: column gh_elevation, data row 3"),
    (["--motion", "{d}/inf_speed.mot"], "inf_speed.mot: column sc_elevation_speed"),
    (["--motion", "{d}/out_of_range.mot"], "out_of_range.mot: elbow_flexion = 200.00°"),
    (["--motion", "{d}/off_thorax.mot"], "off_thorax.mot: the scapula leaves the thorax"),
    (["--motion", "{d}/no_columns.mot"], "not a shoulder_mj motion: missing columns"),
    (["--motion", "{d}/bad_number.mot"], "line 9, column 2 (sc_axial_rotation): not a number: 'x'"),
    (["--motion", "{d}/no_endheader.mot"], "no 'endheader' line"),
    (["--motion", "{d}/binary.bin"], "binary.bin: cannot read storage file"),
    (["--load-kg", "-1"], "--load-kg"),
    (["--load-kg", "nan"], "--load-kg"),
    (["--method", "eals"], "method eals needs EMG excitations (--emg)"),
    (["--emg", "{d}/good_emg.sto"], "excitations need method eals (--method eals)"),
    (["--method", "eals", "--emg", "{d}/emg_nan.sto"], "excitation of deltoid_acromial is nan"),
    (["--method", "eals", "--emg", "{d}/emg_above_one.sto"],
     "excitation of deltoid_acromial is 1.5"),
    (["--method", "eals", "--emg", "{d}/emg_unknown.sto"], "unknown muscle group(s) deltoid_mid"),
    (["--method", "eals", "--emg", "{d}/emg_short.sto"], "excitations cover 0..0.5 s"),
    (["--method", "eals", "--emg", "{d}/emg_no_time.sto"], "no 'time' column"),
    (["--method", "eals", "--emg", "{d}/missing.sto"], "missing.sto"),
    (["--method", "eals", "--emg", "{d}/good_emg.sto", "--epsilon", "-1"], "--epsilon"),
    (["--method", "sls2"], "--method"),
]
CASES += [("analyze", ["analyze", "--strings", "1", "--no-plots", "--motion", "{d}/good.mot",
                       *argv, "--out", "{out}"], text) for argv, text in ANALYZE]

EMG_PROCESS = [
    (["{d}/missing.csv"], {}, "missing.csv"),
    (["{d}/bad_value.csv"], {}, "bad_value.csv, line 3, column 2"),
    (["{d}/bad_header.csv"], {}, "expected 'time'"),
    (["{d}/trial.csv"], {"--map": "{d}/map_unknown.toml"}, "deltoid_mid"),
    (["{d}/trial.csv"], {"--map": "{d}/map_missing_channel.toml"},
     "trial.csv: no EMG of deltoid_acromial (channel 'EMG 9' of the mapping)"),
    (["{d}/nan_emg.csv"], {}, "nan_emg.csv, line 6 (t = 0.004 s), channel 'EMG 1': 1 NaN"),
    (["{d}/trial.csv"], {"--mvc": "{d}/flat_mvc.csv"},
     "MVC of deltoid_acromial (channel 'EMG 1') has no envelope"),
    (["{d}/trial.csv"], {"--mvc": "{d}/missing.csv"}, "missing.csv"),
    (["{d}/trial.csv"], {"--highpass-hz": "0"}, "--highpass-hz"),
    (["{d}/trial.csv"], {"--lowpass-hz": "-4"}, "--lowpass-hz"),
    (["{d}/trial.emg"], {}, "unknown EMG file type '.emg'"),
]
for raw, options, text in EMG_PROCESS:
    settings = {"--mvc": "{d}/mvc.csv", "--map": "{d}/map.toml", "--lowpass-hz": "4", **options}
    CASES.append(("emg-process", ["emg", "process", *raw,
                                  *(x for item in settings.items() for x in item),
                                  "--out", "{out}"], text))
NORAXON = [  # Noraxon exports normalised without MVC, by the peak over the subject's trials
    ("{d}/headerless.exp", "headerless.exp, line 1: numbers without a Noraxon header"),
    ("{d}/nan_run.exp", "nan_run.exp, line 16 (t = 0.012 s), channel 'EMG 2': 3 NaN/inf"),
    ("{d}/short.exp", "short.exp: 100 samples (0.1 s) is shorter than one period of the 4 Hz"),
    ("{d}/unmapped.exp", "unmapped.exp: no EMG of biceps_long (channel 'EMG 2' of the mapping)"),
]
CASES += [("emg-process", ["emg", "process", "{d}/trial.exp", "--peak-over", raw, "--map",
                           "{d}/map.toml", "--lowpass-hz", "4", "--out", "{out}"], text)
          for raw, text in NORAXON]
CASES.append(("emg-process", ["emg", "process", "{d}/trial.exp", "--map", "{d}/map.toml",
                              "--out", "{out}"], "one of the arguments --mvc --peak-over"))

CASES += [(command, _with_out(command, argv), text) for command, argv, text in (
    ("emg-synthetic", ["--co-contraction", "0.9"], "--co-contraction"),
    ("emg-synthetic", ["--noise", "-1"], "--noise"),
    ("emg-synthetic", ["--load-kg", "-2"], "--load-kg"),
    ("emg-synthetic", ["--motion", "{d}/missing.mot"], "missing.mot"),
    ("emg-synthetic", ["--motion", "{d}/nan_q.mot"], "nan_q.mot: column gh_elevation"),
    ("emg-synthetic", ["--motion", "{d}/off_thorax.mot"], "the scapula leaves the thorax"),
    ("emg-synthetic", ["--motion", "{d}/out_of_range.mot"], "elbow_flexion = 200.00°"),
    ("emg-synthetic", ["--seed", "x"], "--seed"),
    ("scale", ["--model", "{d}/missing.toml"], "missing.toml"),
    ("study", ["--parameter", "age"], "age"),
    ("study", ["--parameter", "height", "--values", "tall"], "tall"),
    ("study", ["--samples", "0"], "--samples"),
    ("study", ["--duration", "0"], "--duration"),
    ("study", ["--duration", "nan"], "--duration"),
    ("simulate", ["--duration", "0"], "--duration"),
    ("simulate", ["--duration", "-7"], "--duration"),
    ("simulate", ["--elements", "10"], "--elements"),
    ("simulate", ["--load-kg", "-1"], "--load-kg"),
    ("simulate", ["--window", "-1", "2"], "--window"),
    ("simulate", ["--window", "2", "1"], "window"),
    ("simulate", ["--gh", "both3"], "--gh"),
    ("simulate", ["--motion", "lift"], "--motion"),
)]
CASES += [("scale", ["scale", subject, "--out", "{out}"], text) for subject, text in (
    ("{d}/missing.toml", "missing.toml"),
    ("{d}/binary.bin", "binary.bin"),
    ("{d}/bad_subject.toml", "height_m"),
    ("{d}/subject_unknown.toml", "unknown key 'age'"),
    ("{d}/subject_gender.toml", "gender"),
)]


# --- the inputs --------------------------------------------------------------------------------

def _trc(path: Path, rows: list[list[float]], units: str = "m", rate: str = "100",
         frames: str | None = None, times: list[float] | None = None) -> None:
    names = ("IJ", "PX", "C7", "T8")
    times = times if times is not None else [k / 100 for k in range(len(rows))]
    lines = ["PathFileType\t4\t(X/Y/Z)\tx.trc",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits",
             f"{rate}\t{rate}\t{frames or len(rows)}\t{len(names)}\t{units}",
             "\t".join(["Frame#", "Time", *(f"{n}\t\t" for n in names)]),
             "\t".join(["", "", *(f"{a}{k}" for k in range(1, 5) for a in "XYZ")]), ""]
    lines += ["\t".join([str(k + 1), repr(float(t)), *(repr(float(v)) for v in row)])
              for k, (t, row) in enumerate(zip(times, rows))]
    path.write_text("\n".join(lines) + "\n")


def _storage_text(columns: list[str], rows: np.ndarray) -> str:
    header = ["x", "version=1", f"nRows={len(rows)}", f"nColumns={len(columns)}",
              "inDegrees=no", "endheader", "\t".join(columns)]
    return "\n".join([*header, *("\t".join(map(repr, row)) for row in rows.tolist())]) + "\n"


def _write_inputs(d: Path) -> None:
    from shoulder_mj.kinematics.motion import read_motion
    from shoulder_mj.names import COORDINATES

    (d / "a_file.txt").write_text("not a folder\n")
    (d / "binary.bin").write_bytes(bytes(range(256)) * 4)
    (d / "binary.trc").write_bytes(bytes(range(256)) * 4)
    (d / "not_a_model.toml").write_text("[model]\nspecific_tension_n_per_cm2 = 31.39\n")
    (d / "bad_subject.toml").write_text("height_m = -1.7\n")
    (d / "subject.toml").write_text('gender = "female"\nheight_m = 1.65\nweight_kg = 62.0\n')
    (d / "subject_unknown.toml").write_text("age = 40\n")
    (d / "subject_gender.toml").write_text('gender = "robot"\n')
    for name, value in (("sixty", '"sixty"'), ("true", "true"), ("nan", "nan"), ("zero", "0")):
        (d / f"strings_{name}.toml").write_text(f"deltoid_acromial = {value}\n")
        (d / f"posture_{name}.toml").write_text(f"gh_elevation = {value}\n")
    (d / "strings_unknown.toml").write_text("deltoid_mid = 3\n")
    (d / "posture_720.toml").write_text("gh_elevation = 720\n")
    (d / "posture_unknown.toml").write_text("gh_elev = 30\n")
    (d / "posture_broken.toml").write_text("gh_elevation = = 30\n")
    (d / "spec_sixty.toml").write_text('duration_s = "sixty"\n')
    (d / "spec_unknown.toml").write_text("durations = 3\n")
    (d / "spec_true.toml").write_text("[initial_deg]\ngh_elevation = true\n[final_deg]\n")
    (d / "spec_preset.toml").write_text('preset = "lift"\n')

    # marker files: four thorax markers about 0.1..0.2 m apart
    base = np.array([0.0, 0.0, 0.0, 0.0, -0.18, 0.02, -0.12, 0.0, 0.06, -0.15, -0.2, 0.1])
    rows = [list(base + 1e-4 * k) for k in range(5)]
    _trc(d / "good.trc", rows)
    _trc(d / "mm_as_m.trc", [list(1e3 * np.array(r)) for r in rows], units="m")
    _trc(d / "m_as_mm.trc", rows, units="mm")
    _trc(d / "num_frames.trc", rows, frames="9", times=[0.0, 0.01, 0.02, 0.06, 0.07])
    _trc(d / "data_rate.trc", rows, rate="50")
    _trc(d / "units.trc", rows, units="inch")
    text = (d / "good.trc").read_text().splitlines()
    fields = text[6].split("\t")
    fields[3] = "abc"
    text[6] = "\t".join(fields)
    (d / "not_a_number.trc").write_text("\n".join(text) + "\n")
    (d / "weights_negative.toml").write_text("[weights]\nAC = -1\n")
    (d / "weights_unknown.toml").write_text("[weights]\nXX = 1\n")
    (d / "mapping_unknown.toml").write_text('[markers]\nLAB = "XX"\n')

    # motions: a good one and broken copies
    assert main(["motion", "scapular-abduction", "--samples", "5", "--duration", "1",
                 "--out", str(d / "good.mot")]) == 0
    motion = read_motion(d / "good.mot")
    columns = (d / "good.mot").read_text().splitlines()
    labels = columns[columns.index("endheader") + 1].split("\t")
    data = np.array([[float(v) for v in line.split("\t")]
                     for line in columns[columns.index("endheader") + 2:]])

    def broken(name: str, column: str, row: int, value: float) -> None:
        changed = data.copy()
        changed[row, labels.index(column)] = value
        (d / name).write_text(_storage_text(labels, changed))

    broken("nan_q.mot", "gh_elevation", 2, np.nan)
    broken("inf_speed.mot", "sc_elevation_speed", 1, np.inf)
    broken("out_of_range.mot", "elbow_flexion", 3, np.radians(200))
    broken("off_thorax.mot", "ac_tilt", 2, data[2, labels.index("ac_tilt")] + 0.2)
    (d / "no_columns.mot").write_text(_storage_text(["time", "gh_elevation"],
                                                    data[:, :2]))
    lines = (d / "good.mot").read_text().splitlines()
    first = lines.index("endheader") + 2
    fields = lines[first].split("\t")
    fields[1] = "x"
    lines[first] = "\t".join(fields)
    (d / "bad_number.mot").write_text("\n".join(lines) + "\n")
    (d / "no_endheader.mot").write_text("time\tgh_elevation\n0\t0\n")
    assert labels[:1] == ["time"] and len(COORDINATES) == 11

    # excitations on the motion's time base
    t = np.linspace(0.0, float(motion.time[-1]), 11)
    good = np.column_stack([t, np.full(t.size, 0.2), np.full(t.size, 0.1)])
    emg_columns = ["time", "deltoid_acromial", "biceps_long"]
    (d / "good_emg.sto").write_text(_storage_text(emg_columns, good))
    for name, column, value in (("emg_nan", emg_columns, np.nan),
                                ("emg_above_one", emg_columns, 1.5),
                                ("emg_unknown", ["time", "deltoid_mid", "biceps_long"], 0.3)):
        changed = good.copy()
        changed[4, 1] = value
        (d / f"{name}.sto").write_text(_storage_text(column, changed))
    short = good.copy()
    short[:, 0] = np.linspace(0.0, 0.5, t.size)
    (d / "emg_short.sto").write_text(_storage_text(emg_columns, short))
    (d / "emg_no_time.sto").write_text(_storage_text(["t", *emg_columns[1:]], good))

    # raw EMG
    rng = np.random.default_rng(3)
    tt = np.arange(0, 1.0, 1e-3)
    for name in ("trial", "mvc"):
        noise = rng.normal(size=(tt.size, 2))
        rows = ["time,EMG 1,EMG 2"] + [f"{a:.6f},{b:.8g},{c:.8g}" for a, (b, c) in zip(tt, noise)]
        (d / f"{name}.csv").write_text("\n".join(rows) + "\n")
    lines = (d / "trial.csv").read_text().splitlines()
    lines[2] = lines[2].split(",")[0] + ",abc," + lines[2].split(",")[2]
    (d / "bad_value.csv").write_text("\n".join(lines) + "\n")
    (d / "bad_header.csv").write_text("t,EMG 1\n0,1\n")
    lines = (d / "trial.csv").read_text().splitlines()
    lines[5] = lines[5].split(",")[0] + ",nan," + lines[5].split(",")[2]
    (d / "nan_emg.csv").write_text("\n".join(lines) + "\n")
    flat = ["time,EMG 1,EMG 2"] + [f"{a:.6f},0.5,{b:.8g}" for a, b in zip(tt, noise[:, 1])]
    (d / "flat_mvc.csv").write_text("\n".join(flat) + "\n")
    (d / "trial.emg").write_text("x\n")
    header = "1000.000\t// Measurement rate\n\nFrame #\t{}\t\n"
    for name, channels, samples in (("trial", "EMG 1\tEMG 2", rng.normal(size=(1000, 2))),
                                    ("short", "EMG 1\tEMG 2", rng.normal(size=(100, 2))),
                                    ("unmapped", "EMG 1\tEMG 3", rng.normal(size=(1000, 2)))):
        rows = "".join(f"{k}\t{a:.6f}\t{b:.6f}\t\n" for k, (a, b) in enumerate(samples))
        (d / f"{name}.exp").write_text(header.format(channels) + rows)
        if name == "trial":
            (d / "headerless.exp").write_text(rows)
            samples[12:15, 1] = np.nan
            (d / "nan_run.exp").write_text(header.format(channels) + "".join(
                f"{k}\t{a:.6f}\t{b:.6f}\t\n" for k, (a, b) in enumerate(samples)))
    (d / "map.toml").write_text('[channels]\n"EMG 1" = "deltoid_acromial"\n'
                                '"EMG 2" = "biceps_long"\n')
    (d / "map_unknown.toml").write_text('[channels]\n"EMG 1" = "deltoid_mid"\n')
    (d / "map_missing_channel.toml").write_text('[channels]\n"EMG 9" = "deltoid_acromial"\n')


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    """The inputs folder and, per command, a folder holding its earlier good output."""
    d = tmp_path_factory.mktemp("inputs")
    _write_inputs(d)
    targets = {}
    for command, (kind, argv) in GOOD.items():
        folder = tmp_path_factory.mktemp(command)
        out = folder / TARGET[kind]
        if argv is None:  # a stand-in for a costly command's earlier result
            if kind == "folder":
                out.mkdir()
                (out / "summary.json").write_text('{"earlier": "result"}\n')
                (out / RUN_MANIFEST).write_text('{"files": ["summary.json"]}\n')
            else:
                out.write_text("earlier result\n")
        else:
            assert main([a.format(d=d, out=out) for a in argv]) == 0, command
        targets[command] = folder
    return d, targets


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def _case_id(case) -> str:
    command, argv, _ = case
    return f"{command}:{' '.join(a.replace('{d}/', '') for a in argv[len(BASE[command]) - 2:])}"


def test_at_least_150_bad_inputs():
    assert len(CASES) >= 150
    assert {command for command, _, _ in CASES} == set(GOOD)


@pytest.mark.parametrize("case", CASES, ids=[f"{k}-{_case_id(c)}" for k, c in enumerate(CASES)])
def test_bad_input_is_one_line_and_loses_nothing(case, workspace, capsys):
    command, argv, text = case
    d, targets = workspace
    folder = targets[command]
    out = folder / TARGET[GOOD[command][0]]
    before = {**_snapshot(folder), **_snapshot(d)}
    code = main([a.format(d=d, out=out) for a in argv])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if not line.startswith(("  frame ", "EALS: "))]
    assert code == 2, err
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert text.format(d=d) in lines[0]
    assert {**_snapshot(folder), **_snapshot(d)} == before  # nothing new, nothing changed
    assert not any(p.name.startswith(".shoulder_mj_staging") for p in (*folder.iterdir(),
                                                                       *d.iterdir()))


@pytest.mark.parametrize("argv, text", [
    (["export", "--model", "{d}/binary.bin", "--out", "{d}/x"], "binary.bin"),
    (["motion", "scapular-abduction", "--samples", "0", "--out", "{d}/x.mot"], "--samples"),
    (["analyze", "--motion", "{d}/nan_q.mot", "--out", "{d}/x"], "gh_elevation"),
])
def test_bad_input_in_a_real_console(argv, text, workspace):
    d, _ = workspace
    done = subprocess.run([sys.executable, "-m", "shoulder_mj.cli.main",
                           *(a.format(d=d) for a in argv)], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(Path(__file__).parents[1])})
    assert done.returncode == 2
    assert len(done.stderr.splitlines()) == 1 and text in done.stderr, done.stderr
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize("second", [None, 0.002], ids=["once", "twice"])
def test_ctrl_c_ends_with_one_line_and_keeps_the_earlier_result(workspace, second):
    """Twice: a second SIGINT 2 ms after the first, as a batch worker gets one from the terminal
    and one from the batch; it fell in main's cleanup and skipped the staging folder's removal
    (2 of 40 such runs left it) or came at exit with a traceback."""
    d, targets = workspace
    folder = targets["analyze"]
    before = _snapshot(folder)
    process = subprocess.Popen(
        [sys.executable, "-m", "shoulder_mj.cli.main", "analyze", "--motion", "frontal-abduction",
         "--strings", "10", "--no-plots", "--out", str(folder / "result")],
        stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).parents[1])})
    deadline = time.monotonic() + 300
    while not any(folder.glob(".shoulder_mj_staging-*")):  # staged: the command has started
        assert process.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    time.sleep(1.0)  # well into the analysis (10 strings a group: several seconds of work)
    assert process.poll() is None, "the analysis ended before it could be interrupted"
    process.send_signal(signal.SIGINT)
    if second is not None:
        time.sleep(second)
        process.send_signal(signal.SIGINT)
    err = process.stderr.read()
    # 130, or ended by SIGINT itself after main printed its line and returned 130: measured with
    # `python -m` in 2 of 16 early interrupts (the console script: 130 in 16 of 16); a shell's
    # $? is 130 both ways
    assert process.wait(timeout=60) in (130, -signal.SIGINT), err
    assert err.splitlines() == [
        "shoulder-mj: interrupted; no output written (earlier results unchanged)"]
    assert _snapshot(folder) == before


@pytest.mark.skipif(not hasattr(signal, "SIGXFSZ"), reason="a POSIX file-size limit")
def test_an_error_of_the_file_system_while_writing_ends_with_one_line(tmp_path):
    """An OSError while the command writes (here the process's file-size limit: EFBIG, as a full
    disk's ENOSPC would be) is one line and exit 2, and nothing is moved in place (it ended as a
    traceback: its handler came after the one for every other error)."""
    import resource

    def limited() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # an error to the writer, not a signal
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))

    done = subprocess.run([sys.executable, "-m", "shoulder_mj.cli.main", "motion",
                           "scapular-abduction", "--samples", "400", "--out",
                           str(tmp_path / "x.mot")], capture_output=True, text=True,
                          preexec_fn=limited)
    assert done.returncode == 2, done.stderr
    assert done.stderr.splitlines() == ["shoulder-mj: error: [Errno 27] File too large"]
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_after_the_first_is_ignored_while_the_command_stops():
    """The command's SIGINT handler raises KeyboardInterrupt and ignores the Ctrl-Cs within
    REPEATED_CTRL_C_S after it; one deferred by a cleanup (run_files) goes to that handler when
    the cleanup is done; a later one stops the command again."""
    from shoulder_mj.cli.main import REPEATED_CTRL_C_S, _InterruptWatch
    from shoulder_mj.io.run_files import _deferred_interrupt

    with _InterruptWatch() as watch:
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
        os.kill(os.getpid(), signal.SIGINT)  # while stopping: ignored
        time.sleep(0.01)
        with _deferred_interrupt():
            os.kill(os.getpid(), signal.SIGINT)
        assert watch.received
        time.sleep(REPEATED_CTRL_C_S)
        with pytest.raises(KeyboardInterrupt):  # a Ctrl-C the command did not stop for
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)  # as in a terminal
    try:  # (a shell's background job starts Python with SIGINT ignored)
        with pytest.raises(KeyboardInterrupt):  # deferred with Python's own handler: raised
            with _deferred_interrupt():
                os.kill(os.getpid(), signal.SIGINT)
    finally:
        signal.signal(signal.SIGINT, inherited)


def test_a_failed_solve_writes_no_nan_files(workspace, capsys):
    """Frames that cannot be solved leave the earlier result as it was; the --reserves hint
    appears only where reserves help (infeasible frames, reserves off)."""
    d, targets = workspace
    folder = targets["analyze"]
    before = _snapshot(folder)
    argv = ["analyze", "--motion", str(d / "good.mot"), "--strings", "1", "--no-plots",
            "--load-kg", "200", "--out", str(folder / "result")]
    assert main(argv) == 2
    err = capsys.readouterr().err.splitlines()[-1]
    assert "frames failed" in err and "nothing written" in err and "--reserves" in err
    assert _snapshot(folder) == before


def test_view_html_writes_only_the_html(tmp_path):
    assert main(["view", "--strings", "1", "--html", str(tmp_path / "v.html")]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.html"]


def test_stale_files_of_an_earlier_run_are_removed_and_others_kept(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "old_plot.png").write_text("from an earlier run with other options")
    (out / "notes.txt").write_text("the user's own file")
    (out / RUN_MANIFEST).write_text('{"files": ["old_plot.png", "kept.sto"]}\n')
    run = StagedRun([Output("--out", out, "folder")], ["test"])
    (run.staged(0) / "kept.sto").parent.mkdir(parents=True, exist_ok=True)
    (run.staged(0) / "kept.sto").write_text("new")
    run.commit()
    assert sorted(p.name for p in out.iterdir()) == ["kept.sto", "notes.txt", RUN_MANIFEST]
    assert (out / "kept.sto").read_text() == "new"
    assert not any(p.name.startswith(".shoulder_mj_staging") for p in tmp_path.iterdir())


def test_analyze_can_project_a_motion_onto_the_thorax(workspace, tmp_path, capsys):
    d, _ = workspace
    out = tmp_path / "projected"
    assert main(["analyze", "--motion", str(d / "off_thorax.mot"), "--project", "--strings", "1",
                 "--no-plots", "--out", str(out)]) == 0
    assert (out / "joint_reaction.sto").is_file()


def test_eals_says_which_muscles_have_no_excitations(workspace, tmp_path, capsys):
    d, _ = workspace
    assert main(["analyze", "--motion", str(d / "good.mot"), "--method", "eals", "--emg",
                 str(d / "good_emg.sto"), "--strings", "1", "--no-plots",
                 "--out", str(tmp_path / "eals")]) == 0
    err = capsys.readouterr().err
    assert "has no excitations of deltoid_clavicular," in err
