"""GH centre without the `gu` marker on the 12 trials of the shared real subject (issue 28).

Data: ../shared/data/seth2019 (Seth A, Dong M, Matias R, Delp S 2019, Front. Neurorobot.
13:90; as redistributed by Belli I et al. 2023, PLoS ONE 18(11): e0295003; CC BY 4.0). Markers
of examples/marker_sets/seth2019.toml: IJ, the IJ–C7 and PX–T8 midpoints, AA, TS, AI (the
scapula tracked), EL and the epicondyle midpoint (EM follows), and `gu`, the authors' GH, kept
out of every estimate and of the subject model and used as the reference: RMS and largest
distance [mm] per trial.

Per trial, as `shoulder-mj ik --scale auto` does with `gu` left out: the markers without `gu`
prepared on the generic model (gaps, low-pass), the subject fitted to them
(``subject_fit.fit_subject``), then ``prepare_markers`` on the markers with `gu` and the fitted
subject: its GH estimated without any GH marker is `ik`'s estimate (the code path `ik` takes for
a missing GH), and its landmarks (low-passed, thorax frame) are what every other column uses.

Columns (all with the fitted subject unless said):
- ik's estimator (``estimate_gh_tracked_scapula``): the scapula's point (``scapula_point``: the
  model's GH on its scapula scaled to the trial's AA–TS, AA–AI, TS–AI distances, in the frame
  on TS, AA, AI) moved onto the humerus circle at the trial's mean distances from EM and EL to
  that point;
- main's scapula point before issue 28's change, on the same subject: the model's GH held in
  the frame on TS, AA, AI as the model has it (not scaled to the measured distances);
- the scapula point alone (no humerus circle);
- ik's estimator with the subject scaled by the marker distances only (``scale_to_markers``);
- functional: ``sphere_fit`` of EM and EL in the AA–TS–AI frame (no model);
- reference reading, uses `gu`: the scapula point on the circle at `gu`'s own distances from EM
  and EL (what a known humerus length would give).
Lab protocol (the second table): the subject fitted once, on the abduction trial ABD02 without
`gu`, exactly as `shoulder-mj ik ABD02.trc --scale auto` does (``fitted_subject``: the fit, then
the subject file with the GH-EM, GH-EL distances ik's estimator took on ABD02, its
``[gh_estimate]`` table), written and read back; then every trial as `ik --subject` does:
``prepare_markers`` on the model of that file, the tracked-scapula estimate on the humerus circle
at the file's distances. One trial for all twelve: the humerus length is the subject's, not the
load's, and one calibration trial is what a lab records (ABD02 and ABD22 gave 249.6, 240.4 and
248.3, 239.2 mm); ABD02, the first abduction, because in abduction the humerus turns most about
the scapula, so the distances are observed there. `gu` is never used by the estimate.

Run: python benchmarks/real_subject_gh.py [DATA] [--out FILE]   (DATA: the seth2019 folder;
about 1 CPU minute: one subject fit per trial)
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from shoulder_mj.errors import InputFileError
from shoulder_mj.io.markers import (MarkerTrajectories, marker_definitions, read_marker_mapping,
                                    read_markers)
from shoulder_mj.kinematics.gh_estimation import (estimate_gh_tracked_scapula, scapula_frame,
                                                  scapula_point, sphere_fit,
                                                  sphere_intersection)
from shoulder_mj.kinematics.motion_capture import read_weights
from shoulder_mj.kinematics.reconstruction import prepare_markers
from shoulder_mj.kinematics.scaling import scale_model, scale_to_markers
from shoulder_mj.kinematics.subject_fit import fit_subject, with_measured_humerus
from shoulder_mj.model.definition import ShoulderModel, load_model
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.model.subject import Subject, read_subject, write_subject

MARKER_SET = Path(__file__).resolve().parents[1] / "examples" / "marker_sets" / "seth2019.toml"
CALIBRATION = "ABD02"
"""The trial the lab protocol fits the subject on (module docstring)."""
TARGET_MM = 15.0

ESTIMATORS = {
    "ik": "ik's estimator",
    "unscaled": "same, the model's scapula unscaled (main's point)",
    "point": "scapula point alone",
    "distance_scaled": "ik's estimator, subject scaled by marker distances",
    "functional": "sphere fit of EM, EL in the scapula frame",
    "gu_humerus": "scapula point on gu's humerus circle (uses gu)",
}


def fitted_subject(markers: MarkerTrajectories, generic: ShoulderModel, trial: str
                   ) -> tuple[ShoulderModel, Subject]:
    """The model and the subject file `ik --scale auto` fits to ``markers`` (without `gu`):
    markers prepared on the generic model first, ``fit_subject`` with the marker set's mapping
    and weights, then the humerus distances ik's GH estimate takes on the trial with that model
    (``with_measured_humerus``)."""
    mapping = read_marker_mapping(MARKER_SET)
    weights = read_weights(MARKER_SET, (*marker_definitions(markers.names, mapping),
                                        "AA", "TS", "AI"))
    clean = prepare_markers(markers, Skeleton(generic), mapping=mapping).lab
    fit = fit_subject(generic, clean.subset(markers.names), mapping, weights, source=trial)
    model = fit.scaling.model
    prepared = prepare_markers(markers, Skeleton(model), mapping=mapping)
    return model, with_measured_humerus(fit.subject, prepared, trial)


def protocol_estimate(markers: MarkerTrajectories, subject_file: Path) -> np.ndarray:
    """ik's GH estimate (n, 3) [m, thorax frame] of ``markers`` with `ik --subject
    subject_file`: the model of the file, the humerus distances of its [gh_estimate] table."""
    generic = load_model()
    subject = read_subject(subject_file, generic)
    return prepare_markers(markers, Skeleton(scale_model(generic, subject)),
                           mapping=read_marker_mapping(MARKER_SET),
                           humerus_distances=subject.gh_estimate.distances).gh_estimate


def rigid_point(aa: np.ndarray, ts: np.ndarray, ai: np.ndarray, model: ShoulderModel
                ) -> np.ndarray:
    """The model's GH held in the frame on TS, AA, AI, the model's scapula as it is (main's
    scapula point before issue 28)."""
    lm = model.landmarks
    in_scapula = scapula_frame(lm["TS"], lm["AA"], lm["AI"]).T @ (lm["GH"] - lm["TS"])
    return ts + scapula_frame(ts, aa, ai) @ in_scapula


def on_circle(point: np.ndarray, em: np.ndarray, el: np.ndarray,
              distances: tuple[float, float] | None = None) -> np.ndarray:
    """``point`` (n, 3) moved to the nearest point of the humerus circle at ``distances`` (by
    default the trial's mean distances from EM and EL to ``point``)."""
    if distances is None:
        distances = tuple(float(np.mean(np.linalg.norm(p - point, axis=1))) for p in (em, el))
    return sphere_intersection(em, el, *distances).closest(point[:, None])[1][:, 0]


def trial_estimates(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray], Subject]:
    """`gu` (n, 3) [m], every estimator's GH (n, 3) for one trial (thorax frame), and the
    subject file `ik --scale auto` writes for the trial."""
    mapping = read_marker_mapping(MARKER_SET)
    markers = read_markers(path, mapping)
    without = markers.subset(tuple(m for m in markers.names if m != "GH"))
    generic = load_model()
    subject, subject_file = fitted_subject(without, generic, path.name)
    prepared = prepare_markers(markers, Skeleton(subject), mapping=mapping)
    p = prepared.landmarks
    tracked = [p[c] for c in ("AA", "TS", "AI")]
    em, el, gu = p["EM"], p["EL"], p["GH"]
    definitions = marker_definitions(without.names, mapping)
    scaled = scale_to_markers(generic, without, definitions).model
    frame = scapula_frame(p["TS"], p["AA"], p["AI"])
    local = np.stack([np.einsum("nji,nj->ni", frame, x - p["TS"]) for x in (em, el)], axis=1)
    centre, _ = sphere_fit(local)
    point = scapula_point(*tracked, subject)
    gu_distances = tuple(float(np.mean(np.linalg.norm(gu - x, axis=1))) for x in (em, el))
    return gu, {
        "ik": prepared.gh_estimate,
        "unscaled": on_circle(rigid_point(*tracked, subject), em, el),
        "point": point,
        "distance_scaled": estimate_gh_tracked_scapula(*tracked, em, el, scaled),
        "functional": p["TS"] + frame @ centre,
        "gu_humerus": on_circle(point, em, el, gu_distances),
    }, subject_file


def distances_mm(gh: np.ndarray, gu: np.ndarray) -> tuple[float, float]:
    """RMS and largest distance [mm] of ``gh`` from ``gu`` (n, 3) [m]."""
    distance = 1e3 * np.linalg.norm(gh - gu, axis=1)
    return float(np.sqrt(np.mean(distance**2))), float(distance.max())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", nargs="?", type=Path, default=Path("../shared/data/seth2019"))
    parser.add_argument("--out", type=Path, help="also write the table to this file")
    args = parser.parse_args()
    trials = sorted((args.data / "markers").glob("*.trc"))
    if not trials:
        parser.error(f"no markers/*.trc under {args.data}")
    start = time.process_time()
    lines = [f"Per-trial rule (`ik --scale auto` on each trial): RMS / largest distance to gu "
             f"[mm]; met: ik's estimator within {TARGET_MM:g} mm RMS",
             "", "| trial | frames | " + " | ".join(ESTIMATORS.values()) + " | met |",
             "|---|---|" + "---|" * (len(ESTIMATORS) + 1)]
    worst = dict.fromkeys(ESTIMATORS, 0.0)
    seen: dict[str, np.ndarray] = {}
    subjects: dict[str, Subject] = {}
    for path in trials:
        try:
            gu, estimates, subjects[path.stem] = trial_estimates(path)
        except InputFileError as exc:  # the other trials still run
            lines.append(f"| {path.stem} | not read: {exc} |")
            continue
        seen[path.stem] = gu
        cells = []
        for name, gh in estimates.items():
            rms, largest = distances_mm(gh, gu)
            worst[name] = max(worst[name], rms)
            cells.append(f"{rms:.1f} / {largest:.1f}")
        met = "met" if distances_mm(estimates["ik"], gu)[0] <= TARGET_MM else "not met"
        lines.append(f"| {path.stem} | {gu.shape[0]} | " + " | ".join(cells) + f" | {met} |")
        print(lines[-1], flush=True)
    lines.append("| worst RMS | | " + " | ".join(f"{v:.1f}" for v in worst.values()) + " | |")
    if CALIBRATION in subjects:
        humerus = subjects[CALIBRATION].gh_estimate
        lines += ["", f"Lab protocol: the subject fitted on {CALIBRATION} without gu (`ik "
                  f"{CALIBRATION}.trc --scale auto`; GH-EM, GH-EL {1e3 * humerus.gh_em_m:.1f}, "
                  f"{1e3 * humerus.gh_el_m:.1f} mm), every trial with `ik --subject` of it: "
                  f"RMS / largest distance to gu [mm], met: within {TARGET_MM:g} mm RMS", "",
                  "| trial | RMS / largest [mm] | met |", "|---|---|---|"]
        with tempfile.TemporaryDirectory() as folder:
            subject_file = write_subject(Path(folder) / f"{CALIBRATION}_subject.toml",
                                         subjects[CALIBRATION])
            protocol_worst = 0.0
            for path in trials:
                if path.stem not in seen:
                    continue
                markers = read_markers(path, read_marker_mapping(MARKER_SET))
                rms, largest = distances_mm(protocol_estimate(markers, subject_file),
                                            seen[path.stem])
                protocol_worst = max(protocol_worst, rms)
                lines.append(f"| {path.stem} | {rms:.1f} / {largest:.1f} | "
                             f"{'met' if rms <= TARGET_MM else 'not met'} |")
                print(lines[-1], flush=True)
        lines.append(f"| worst RMS | {protocol_worst:.1f} | |")
    lines += ["", f"CPU {time.process_time() - start:.0f} s"]
    print("\n".join(lines))
    if args.out:
        args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
