"""Parameter study of the subject-specific scaling (SPEC §3, thesis section 2.2.6, Fig 2.5).

One subject parameter of the generic male is varied at a time; each variant is scaled
(`scaling.scale_model`), exported to MJCF, moved through the scapular-plane abduction preset
(0 → 150°, Ludewig rhythm) on its own skeleton and solved with SLS (stability cone on, nothing
in the hand). The GH joint reaction of the variants is compared along the abduction angle: the
rotation of the humerus from its rest orientation, the preset's elevation variable (this
generic model's resting shaft is 2.8° off the vertical, so the shaft-to-vertical angle that
`analyze` reports runs 2.8° → 148.2°). docs/study.md has the results beside the thesis's.
"""

from __future__ import annotations

import csv
import json
import math
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pinocchio as pin

from shoulder_mj.errors import InvalidParameterError, SolverError
from shoulder_mj.export import MJCF_FILE, export_model
from shoulder_mj.dynamics.loadsharing import LoadSharing, LoadSharingResult
from shoulder_mj.model.definition import ShoulderModel, load_model
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.io.figures import pyplot, save_figure
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.kinematics.scaling import glenoid_angles, scale_model
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.model.subject import Subject, generic_subject
from shoulder_mj.workflows.runner import Task, run_tasks

MOTION = "scapular-abduction"
REPORT_ELEVATIONS_DEG: tuple[float, ...] = (20.0, 60.0, 90.0, 120.0, 150.0)
ROTATOR_CUFF: tuple[str, ...] = ("supraspinatus", "infraspinatus", "subscapularis",
                                 "teres_minor")
ELEVATION_TOLERANCE = 1e-9  # [rad]: report angles this close to the motion's ends are inside it
# Thesis section 2.2.6: generic α_GI 7°, positive = superior tilt (the opposite of this model's
# sign): a change Δ here is the thesis's 7° - Δ.
THESIS_GENERIC_INCLINATION_DEG = 7.0
# Thesis Fig 2.5 / section 2.3, generic male: (abduction [deg], JRF [N]).
THESIS_GENERIC_JRF: tuple[tuple[float, float], ...] = ((20.0, 276.0), (60.0, 422.0),
                                                       (122.0, 585.0))


@dataclass(frozen=True)
class StudyParameter:
    """A subject parameter to vary: `values` [unit] are the thesis's variants (section 2.2.6)
    with the generic value. It sets the `Subject` field `subject_field`, or is a change whose
    value `neutral` leaves the model as it is."""

    name: str
    description: str
    unit: str
    values: tuple[float | str, ...]
    subject_field: str | None = None
    neutral: float | None = None

    def base_value(self, model: ShoulderModel) -> float | str:
        """The value that reproduces `model` (its subject's, or the neutral change)."""
        return model.subject[self.subject_field] if self.subject_field else self.neutral

    def label(self, value: float | str) -> str:
        """How a variant is named in tables and legends (with the unit)."""
        if self.name == "gender":
            return str(value)
        if self.name == "glenoid-inclination":
            return f"{value:+g}° (thesis {THESIS_GENERIC_INCLINATION_DEG - value:g}°)"
        return f"{value:g} {self.unit}"


PARAMETERS: dict[str, StudyParameter] = {p.name: p for p in (
    StudyParameter("gender", "gender", "", ("male", "female"), subject_field="gender"),
    StudyParameter("height", "height l_H", "m", (1.60, 1.86, 1.95), subject_field="height_m"),
    StudyParameter("weight", "body mass m_B", "kg", (60.0, 85.5, 100.0),
                   subject_field="weight_kg"),
    # thesis: 7° generic, varied to -7° (fossa facing further down) and 15° (section 2.2.6);
    # this model's α_GI grows as the fossa turns down (docs/scaling.md): changes +14° and -8°
    StudyParameter("glenoid-inclination", "glenoid inclination change Δα_GI (+ = fossa "
                   "facing further down)", "°", (14.0, 0.0, -8.0), neutral=0.0),
    StudyParameter("rc-pcsa", "rotator-cuff PCSA (supraspinatus, infraspinatus, "
                   "subscapularis, teres minor)", "%", (100.0, 50.0), neutral=100.0),
)}


@dataclass(frozen=True)
class StudyVariant:
    """One variant: its value [parameter unit], whether it reproduces the study's base model
    (`generic`), the subject it scaled to, the abduction angle of every frame [rad] and the SLS
    result (NaN rows at failed frames)."""

    label: str
    value: float | str
    generic: bool
    subject: Subject
    elevation: np.ndarray
    result: LoadSharingResult

    @property
    def jrf(self) -> np.ndarray:
        """JRF magnitude per frame [N]."""
        return self.result.jrf

    def jrf_at(self, elevations_deg: Sequence[float]) -> np.ndarray:
        """JRF [N] linearly interpolated at abduction angles [deg]; NaN next to failed frames
        and outside the motion."""
        angles = np.radians(np.asarray(elevations_deg, dtype=float))
        low, high = self.elevation.min(), self.elevation.max()
        inside = (angles >= low - ELEVATION_TOLERANCE) & (angles <= high + ELEVATION_TOLERANCE)
        values = np.interp(np.clip(angles, low, high), self.elevation, self.jrf)
        return np.where(inside, values, np.nan)

    @property
    def peak(self) -> tuple[float, float]:
        """(peak JRF [N], its abduction angle [deg]) over the solved frames; NaN if none."""
        if not np.isfinite(self.jrf).any():
            return math.nan, math.nan
        i = int(np.nanargmax(self.jrf))
        return float(self.jrf[i]), math.degrees(self.elevation[i])

    def row(self) -> dict[str, float | str | int]:
        """The table row: JRF at REPORT_ELEVATIONS_DEG [N], peak [N, % BW, deg], failures."""
        peak, angle = self.peak
        row: dict[str, float | str | int] = {"variant": self.label}
        row.update({f"jrf_{a:g}deg_n": float(f)
                    for a, f in zip(REPORT_ELEVATIONS_DEG, self.jrf_at(REPORT_ELEVATIONS_DEG))})
        row.update(peak_n=peak, peak_bw_percent=100 * peak / self.result.body_weight,
                   peak_elevation_deg=angle, failed_frames=len(self.result.failures))
        return row


@dataclass(frozen=True)
class StudyResult:
    """The variants of one parameter along the same preset motion (SPEC §3, Fig 2.5)."""

    parameter: StudyParameter
    variants: tuple[StudyVariant, ...]
    duration_s: float
    samples: int
    strings: int

    def table(self) -> list[dict[str, float | str | int]]:
        return [v.row() for v in self.variants]

    def format_table(self) -> str:
        """The table as aligned text (N rounded, % BW and angles to 0.1)."""
        head = ["variant", *(f"{a:g}°" for a in REPORT_ELEVATIONS_DEG), "peak N", "peak %BW",
                "peak at", "failed"]
        lines = []
        for v in self.variants:
            r = v.row()
            lines.append([r["variant"] + (" [generic]" if v.generic else ""),
                          *(_number(r[f"jrf_{a:g}deg_n"], ".0f") for a in REPORT_ELEVATIONS_DEG),
                          _number(r["peak_n"], ".0f"), _number(r["peak_bw_percent"], ".1f"),
                          _number(r["peak_elevation_deg"], ".1f") + "°", str(r["failed_frames"])])
        widths = [max(len(row[k]) for row in [head, *lines]) for k in range(len(head))]
        title = (f"GH JRF [N], {MOTION} 0-150° in {self.duration_s:g} s, {self.samples} "
                 f"frames, {self.strings} strings; {self.parameter.description}")
        return "\n".join([title] + ["  ".join(c.rjust(w) for c, w in zip(row, widths))
                                    for row in [head, *lines]])

    def summary(self) -> dict:
        """JSON-ready: settings, and per variant its subject, table row, failures and curve."""
        return {
            "parameter": self.parameter.name,
            "description": self.parameter.description,
            "unit": self.parameter.unit,
            "motion": {"preset": MOTION, "duration_s": self.duration_s, "samples": self.samples,
                       "elevation": "abduction angle: rotation of the humerus from rest [deg]"},
            "strings": self.strings,
            "variants": [{
                "label": v.label, "value": v.value, "generic": v.generic,
                "subject": _subject_summary(v.subject),
                "row": {k: _finite(x) for k, x in v.row().items()},
                "failed_frames": [{"frame": i, "time_s": t, "reason": r}
                                  for i, t, r in v.result.failures],
                "elevation_deg": np.degrees(v.elevation).tolist(),
                "jrf_n": [_finite(x) for x in v.jrf],
            } for v in self.variants],
        }

    def write(self, directory: str | Path) -> dict[str, Path]:
        """study_<parameter>.csv, .json and .png in `directory`."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        stem = out / f"study_{self.parameter.name}"
        paths = {"csv": stem.with_suffix(".csv"), "json": stem.with_suffix(".json")}
        rows = self.table()
        with paths["csv"].open("w", newline="", encoding="utf-8") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows([{k: format(x, ".10g") if isinstance(x, float) else x
                               for k, x in r.items()} for r in rows])
        paths["json"].write_text(json.dumps(self.summary(), indent=2, ensure_ascii=False) + "\n",
                                 encoding="utf-8")
        paths["png"] = _plot(self, stem.with_suffix(".png"))
        return paths


def study_parameter(name: str) -> StudyParameter:
    if name not in PARAMETERS:
        raise InvalidParameterError(f"unknown study parameter {name!r}; known: "
                                    + ", ".join(PARAMETERS))
    return PARAMETERS[name]


def variant_subject(model: ShoulderModel, parameter: StudyParameter,
                    value: float | str) -> Subject:
    """`model`'s subject with one parameter changed (SPEC §3): gender, height [m], weight [kg],
    glenoid inclination change [deg] (absolute α_GI = the model's + change, Eq 2.16) or the
    rotator-cuff PCSAs [% of the model's]. Invalid values raise the subject's validation error."""
    base = generic_subject(model)
    try:
        if parameter.subject_field:
            return replace(base, **{parameter.subject_field: value})
        if parameter.name == "glenoid-inclination":
            generic = glenoid_angles(model.landmarks).inclination
            return replace(base, glenoid_inclination=generic + math.radians(value))
        return replace(base, pcsa_cm2={g: model.muscles[g].pcsa_cm2 * value / 100
                                       for g in ROTATOR_CUFF})
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"study {parameter.name} value {parameter.label(value)!r}: "
                                    f"{exc}") from None


def parse_value(parameter: StudyParameter, text: float | str) -> float | str:
    """A variant value from the command line or the API: a gender word, or a number."""
    if parameter.name == "gender":
        return str(text)
    if isinstance(text, bool):
        raise InvalidParameterError(f"study {parameter.name}: value {text!r} is not a number")
    try:
        return float(text)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"study {parameter.name}: value {text!r} is not a number "
                                    f"(of {parameter.unit})") from None


def abduction_angle(skeleton: Skeleton, q: np.ndarray) -> np.ndarray:
    """Rotation angle [rad] of the humerus frame from its rest orientation at each frame of q
    (n, 11): the elevation variable of the presets, which turn the humerus about one axis."""
    frame = skeleton.pin_model.getFrameId("humerus")
    rest = skeleton.model.frames["humerus"].rotation
    angles = np.empty(len(q))
    for i, posture in enumerate(q):
        pin.framesForwardKinematics(skeleton.pin_model, skeleton.pin_data,
                                    skeleton.to_pinocchio(posture))
        turn = skeleton.pin_data.oMf[frame].rotation @ rest.T
        angles[i] = np.linalg.norm(pin.log3(turn))
    return angles


def sls_abduction(model: ShoulderModel, samples: int, duration: float,
                  strings: dict[str, int] | int | None) -> tuple[np.ndarray, LoadSharingResult]:
    """Abduction angle [rad] and SLS (strict=False) of `model` along the scapular-plane preset."""
    skeleton = Skeleton(model)
    with tempfile.TemporaryDirectory() as folder:
        paths = MusclePaths.from_file(export_model(model, folder, strings)[MJCF_FILE])
    motion = preset_motion(MOTION, duration, samples, skeleton=skeleton)
    result = LoadSharing(model, paths, skeleton).sls(motion.time, motion.q, motion.qdot,
                                                     motion.qddot, strict=False)
    return abduction_angle(skeleton, motion.q), result


def run_study(parameter: str, values: Sequence[float | str] | None = None, samples: int = 151,
              *, duration: float = 5.0, strings: dict[str, int] | int | None = None,
              model: ShoulderModel | None = None,
              progress: Callable[[int, int], None] | None = None, jobs: int | None = None,
              dask: str | None = None) -> StudyResult:
    """Vary one subject `parameter` (PARAMETERS) of the generic `model` over `values` (default:
    the thesis's variants) and run the scapular-plane abduction with SLS for each (Fig 2.5),
    each variant in its own worker process, `jobs` at a time (default: every core) or on the
    Dask scheduler `dask` (runner.py). Every value is validated before any variant runs;
    `progress(done, total)` before the first and after each."""
    spec = study_parameter(parameter)
    model = model or load_model()
    chosen = [parse_value(spec, v) for v in (spec.values if values is None else values)]
    if not chosen:
        raise InvalidParameterError(f"study {spec.name}: no values given")
    repeated = sorted({spec.label(v) for v in chosen if chosen.count(v) > 1})
    if repeated:
        raise InvalidParameterError(f"study {spec.name}: value{'s' if len(repeated) > 1 else ''}"
                                    f" {', '.join(repeated)} given more than once")
    subjects = [variant_subject(model, spec, v) for v in chosen]
    tasks = [Task(spec.label(v), "shoulder_mj.workflows.study:sls_abduction",
                  (scale_model(model, subject), samples, duration, strings))
             for v, subject in zip(chosen, subjects)]
    outcomes = run_tasks(tasks, jobs, dask, progress)
    if any(o.status in ("interrupted", "not run") for o in outcomes):
        raise KeyboardInterrupt
    failed = next((o for o in outcomes if o.status == "failed"), None)
    if failed is not None:
        raise SolverError(f"study {spec.name} {failed.task.name}: {failed.error}")
    variants = [StudyVariant(spec.label(v), v, v == spec.base_value(model), subject,
                             *outcome.value)
                for v, subject, outcome in zip(chosen, subjects, outcomes)]
    return StudyResult(spec, tuple(variants), float(duration), samples,
                       len(variants[0].result.string_names))


def _number(x: float, spec: str) -> str:
    return "failed" if not math.isfinite(x) else format(x, spec)


def _finite(x):
    """JSON has no NaN: None instead."""
    return None if isinstance(x, float) and not math.isfinite(x) else x


def _subject_summary(subject: Subject) -> dict:
    angle = subject.glenoid_inclination
    return {"gender": subject.gender, "height_m": subject.height_m,
            "weight_kg": subject.weight_kg, "shoulder_width_m": subject.shoulder_width_m,
            "glenoid_inclination_deg": None if angle is None else math.degrees(angle),
            "pcsa_cm2": dict(subject.pcsa_cm2)}


def _plot(study: StudyResult, path: Path) -> Path:
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for v in study.variants:
        ax.plot(np.degrees(v.elevation), v.jrf, lw=2,
                label=v.label + (" [generic]" if v.generic else ""))
    angles, forces = zip(*THESIS_GENERIC_JRF)
    ax.plot(angles, forces, "kx", ms=8, label="thesis generic (Fig 2.5)")
    ax.set_xlabel("humerothoracic elevation (abduction from rest) [deg]")
    ax.set_ylabel("GH joint reaction force [N]")
    ax.set_title(f"Scapular-plane abduction, SLS: {study.parameter.description}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)
