"""Why the GH reaction of the default model differs from the thesis's (Fig 2.5) and from the real
abduction (issue 25): one ingredient changed at a time, SLS with the strings' strength constant
(Eq 2.12 as the thesis prints it, the model before issue 25) and at their length (the default
since), unloaded scapular-plane abduction, elbow extended. Prints the tables of
benchmarks/README_loadsharing.md.

    python benchmarks/gh_reaction_decomposition.py   # about 3 min; the real trial needs ../shared
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from validation import SETH, SETH_MAPPING  # noqa: E402

from shoulder_mj.dynamics.loadsharing import LoadSharing  # noqa: E402
from shoulder_mj.export import MJCF_FILE, export_model  # noqa: E402
from shoulder_mj.io.markers import marker_definitions, read_marker_mapping, read_markers  # noqa
from shoulder_mj.kinematics.motion import Motion, constrained_motion, quintic, read_motion  # noqa
from shoulder_mj.kinematics.rhythm import (LudewigRhythm, RhythmMapping, elevation_path,  # noqa
                                           preset_motion, scapular_plane)
from shoulder_mj.kinematics.scaling import glenoid_angles, scale_model, scale_to_markers  # noqa
from shoulder_mj.model.definition import ShoulderModel, load_model  # noqa: E402
from shoulder_mj.model.muscle_paths import MusclePaths  # noqa: E402
from shoulder_mj.model.skeleton import Skeleton  # noqa: E402
from shoulder_mj.model.subject import generic_subject  # noqa: E402

CUFF = ("supraspinatus", "infraspinatus", "subscapularis", "teres_minor")
DELTOID = ("deltoid_clavicular", "deltoid_acromial", "deltoid_scapular")
# The TSM's cuff F_max [N] (ThoracoscapularShoulderModel.osim, Seth et al. 2019; parts summed)
TSM_CUFF_N = {"supraspinatus": 326.2 + 543.2, "infraspinatus": 1037.4 + 967.4,
              "subscapularis": 540.4 + 609.0 + 854.0, "teres_minor": 695.8}
# Iannotti et al. 1992: glenoid height 39 ± 3.5 mm, width 29 ± 3.2 mm: the fossa ± 1 SD
FOSSA_SD = (3.5 / 39.0, 3.2 / 29.0)
STRENGTHS = ("constant", "force-length")


def sls(model: ShoulderModel, motion: Motion | None = None, **options):
    """SLS of `model` along `motion` (default: the scapular-abduction preset, 3 s, 151 frames)."""
    skeleton = Skeleton(model)
    with tempfile.TemporaryDirectory() as folder:
        paths = MusclePaths.from_file(export_model(model, folder)[MJCF_FILE])
    if motion is None:
        motion = preset_motion("scapular-abduction", skeleton=skeleton)
    sharing = LoadSharing(model, paths, skeleton, **options)
    return sharing.sls(motion.time, motion.q, motion.qdot, motion.qddot, strict=False)


def summary(result, rising: np.ndarray | None = None) -> str:
    """JRF at 20° and 90°, peak (elevation), 120°/90°: on the frames `rising` (default all; a
    real trial: its raising phase, elevation monotonic there)."""
    keep = np.ones(len(result.time), bool) if rising is None else rising
    elevation, jrf = result.elevation[keep], result.jrf[keep]
    order = np.argsort(elevation)
    at = {a: float(np.interp(math.radians(a), elevation[order], jrf[order])) for a in (20, 90, 120)}
    peak = int(np.nanargmax(jrf))
    solved = sum(s == "solved" for s in np.array(result.status)[keep])
    return (f"{at[20]:4.0f} | {at[90]:4.0f} ({100 * at[90] / result.body_weight:2.0f} % BW) | "
            f"{jrf[peak]:4.0f} at {math.degrees(elevation[peak]):3.0f}° | "
            f"{at[120] / at[90]:.2f} | {solved}/{keep.sum()}")


def with_pcsa(model: ShoulderModel, pcsa: dict[str, float]) -> ShoulderModel:
    muscles = dict(model.muscles)
    for group, value in pcsa.items():
        muscles[group] = dataclasses.replace(muscles[group], pcsa_cm2=value,
                                             max_isometric_force=model.specific_tension * value)
    return dataclasses.replace(model, muscles=muscles)


def with_glenoid(model: ShoulderModel, change_deg: float) -> ShoulderModel:
    inclination = glenoid_angles(model.landmarks).inclination + math.radians(change_deg)
    return scale_model(model, dataclasses.replace(generic_subject(model),
                                                  glenoid_inclination=inclination))


def with_fossa(model: ShoulderModel, factors: tuple[float, float]) -> ShoulderModel:
    g = model.glenoid
    return dataclasses.replace(model, glenoid=dataclasses.replace(
        g, radius_inferior_superior=g.radius_inferior_superior * factors[0],
        radius_posterior_anterior=g.radius_posterior_anterior * factors[1]))


def with_humerus_com(model: ShoulderModel, fraction: float) -> ShoulderModel:
    lm = model.landmarks
    humerus = dataclasses.replace(model.segments["humerus"],
                                  com=lm["GH"] + fraction * (lm["HU"] - lm["GH"]))
    return dataclasses.replace(model, segments={**model.segments, "humerus": humerus})


class MeasuredRhythm(LudewigRhythm):
    """The six ISB angles of a measured motion, fitted like Ludewig's (quadratic in the
    humerothoracic elevation), so the preset can follow them instead."""

    def __init__(self, skeleton: Skeleton, q: np.ndarray, elevation: np.ndarray):
        mapping = RhythmMapping(skeleton)
        angles = [mapping.implied_angles(posture) for posture in q]
        self.fits = {name: np.polynomial.Polynomial.fit(elevation, [a[name] for a in angles], 2)
                     for name in angles[0]}


def preset(skeleton: Skeleton, rhythm: LudewigRhythm | None = None, duration: float = 3.0,
           quasi_static: bool = False) -> Motion:
    """The scapular-abduction preset (rhythm.preset_motion) with another rhythm or without its
    velocities and accelerations."""
    path = elevation_path(RhythmMapping(skeleton, rhythm), scapular_plane(skeleton), 0.0,
                          math.radians(150.0))
    time, zero = np.linspace(0.0, duration, 151), np.zeros(1)
    elevation, rate, acceleration = (v[:, 0] for v in quintic(
        time, duration, zero, np.array([math.radians(150.0)]), zero, zero, zero, zero))
    if quasi_static:
        rate, acceleration = 0 * rate, 0 * acceleration
    first, second = path.evaluate(elevation, 1), path.evaluate(elevation, 2)
    return constrained_motion(skeleton, time, path.evaluate(elevation), first * rate[:, None],
                              second * rate[:, None] ** 2 + first * acceleration[:, None])


def real_trial(folder: Path, scale: str) -> Path:
    mapping = folder / "seth2019.toml"
    mapping.write_text(SETH_MAPPING)
    out = folder / f"abd02_{scale}.mot"
    subprocess.run([sys.executable, "-m", "shoulder_mj.cli.main", "ik",
                    str(SETH / "markers" / "ABD02.trc"), "--mapping", str(mapping), "--scale",
                    scale, "--out", str(out)], check=True, capture_output=True)
    return out


def ingredient_rows(model: ShoulderModel) -> list[tuple[str, dict]]:
    skeleton = Skeleton(model)
    alpha = math.degrees(glenoid_angles(model.landmarks).inclination)
    cuff = {g: model.muscles[g].pcsa_cm2 for g in CUFF}
    rows = [
        ("default model, preset 3 s (reference row)", dict(model=model)),
        (f"α_GI {alpha:.1f}° → 7° (this model's sign: fossa 3.6° further down)",
         dict(model=with_glenoid(model, 7.0 - alpha))),
        (f"α_GI {alpha:.1f}° → −7° (the thesis's sign, + = up: fossa 10.4° up)",
         dict(model=with_glenoid(model, -7.0 - alpha))),
        ("cone: fossa −1 SD (Iannotti 1992: 35.5 × 25.8 mm)",
         dict(model=with_fossa(model, tuple(1 - f for f in FOSSA_SD)))),
        ("cone: fossa +1 SD (42.5 × 32.2 mm)",
         dict(model=with_fossa(model, tuple(1 + f for f in FOSSA_SD)))),
        ("cone off", dict(model=model, stability=False)),
        ("cuff PCSA −50 % (thesis section 2.2.6)",
         dict(model=with_pcsa(model, {g: v / 2 for g, v in cuff.items()}))),
        ("cuff PCSA of the TSM (Seth 2019 F_max / K)",
         dict(model=with_pcsa(model, {g: f / model.specific_tension
                                      for g, f in TSM_CUFF_N.items()}))),
        ("deltoid PCSA −50 % (sensitivity, no source)",
         dict(model=with_pcsa(model, {g: model.muscles[g].pcsa_cm2 / 2 for g in DELTOID}))),
        ("arm inertia: humerus COM at GH–HU midpoint (de Leva 57.7 % now)",
         dict(model=with_humerus_com(model, 0.5))),
        ("cost: no joint stops (the elbow held by muscles, as the thesis had none)",
         dict(model=dataclasses.replace(model, joint_stops=()))),
        ("rhythm: preset quasi-static (no velocities, accelerations)",
         dict(model=model, motion=preset(skeleton, quasi_static=True))),
        ("rhythm: preset in 5 s", dict(model=model, motion=preset(skeleton, duration=5.0))),
    ]
    return rows


def main() -> int:
    warnings.simplefilter("ignore", RuntimeWarning)
    model = load_model()
    header = ("| ingredient | strength | 20° [N] | 90° [N] | peak | 120°/90° | frames solved |\n"
              "|---|---|---|---|---|---|---|")
    print("## One ingredient at a time (unloaded scapular abduction, elbow extended, SLS)\n")
    print(header)
    for label, case in ingredient_rows(model):
        options = {k: v for k, v in case.items() if k != "model"}
        for strength in STRENGTHS:
            result = sls(case["model"], **options, strength=strength)
            print(f"| {label if strength == STRENGTHS[0] else ''} | {strength} | "
                  f"{summary(result)} |")
    if not SETH.exists():
        print("\n(real trial skipped: no ../shared/data/seth2019)")
        return 0
    print("\n## Preset vs the real abduction (Seth 2019 ABD02, `ik --scale auto`)\n")
    print(header)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        scaled_path = real_trial(folder, "auto")
        generic_path = real_trial(folder, "none")
        mapping = read_marker_mapping(folder / "seth2019.toml")
        markers = read_markers(SETH / "markers" / "ABD02.trc", mapping)
        scaled = scale_to_markers(model, markers, marker_definitions(markers.names, mapping),
                                  source="ABD02").model
        cases = []
        for name, subject_model, path in (("subject-scaled", scaled, scaled_path),
                                          ("generic", model, generic_path)):
            skeleton = Skeleton(subject_model)
            trial = read_motion(path, skeleton)
            elevation = _elevation(skeleton, trial)
            rising = np.arange(len(trial.time)) <= int(np.argmax(elevation))
            still = dataclasses.replace(trial, qdot=0 * trial.qdot, qddot=0 * trial.qddot)
            cases += [(f"ABD02 on the {name} model, raising phase", subject_model, trial, rising),
                      (f"ABD02 on the {name} model, raising phase quasi-static", subject_model,
                       still, rising)]
            if name == "subject-scaled":
                cases.append(("preset on the subject-scaled model", subject_model,
                              preset(skeleton), None))
                up = rising & (np.degrees(elevation) > 15.0)
                rhythm = MeasuredRhythm(skeleton, trial.q[up], elevation[up])
                cases.append(("preset with ABD02's measured rhythm (subject-scaled model)",
                              subject_model, preset(skeleton, rhythm), None))
        for label, subject_model, motion, rising in cases:
            for strength in STRENGTHS:
                result = sls(subject_model, motion, strength=strength)
                print(f"| {label if strength == STRENGTHS[0] else ''} | {strength} | "
                      f"{summary(result, rising)} |")
    return 0


def _elevation(skeleton: Skeleton, motion: Motion) -> np.ndarray:
    from shoulder_mj.dynamics.inverse_dynamics import InverseDynamics

    return InverseDynamics(skeleton).along(motion.time, motion.q, motion.qdot,
                                           motion.qddot).humerothoracic_elevation


if __name__ == "__main__":
    sys.exit(main())
