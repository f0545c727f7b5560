"""GH centre without the `gu` marker on the 12 trials of the shared real subject (issue 28).

Data: ../shared/data/seth2019 (Seth A, Dong M, Matias R, Delp S 2019, Front. Neurorobot.
13:90; as redistributed by Belli I et al. 2023, PLoS ONE 18(11): e0295003; CC BY 4.0). Markers
IJ, the IJ–C7 and PX–T8 midpoints, AA, TS, AI (the scapula tracked), EL and the epicondyle
midpoint (EM follows), and `gu`, the authors' GH, kept out of every estimate and used as the
reference: RMS and largest distance [mm] per trial.

Estimators:
- tracked scapula (``estimate_gh_tracked_scapula``): the subject model's GH in the frame on TS,
  AA, AI, moved onto the humerus circle; the subject model is the generic one scaled to the
  trial's markers without `gu` (``scale_to_markers``). The circle's GH–EM and GH–EL distances
  from the trial (the default: mean distances from EM and EL to the scapula's point), or the
  model's: scaled without `gu` (the humerus by the epicondyle width alone) and with `gu` in
  the scaling (what `ik --scale auto` does today; the humerus length then comes from `gu`);
- the scapula's point alone (no humerus circle);
- functional: ``sphere_fit`` of EM and EL in the scapula frame (no model).

Run: python benchmarks/real_subject_gh.py [DATA]   (DATA: the seth2019 folder)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from shoulder_mj.errors import InputFileError
from shoulder_mj.io.markers import (MarkerMapping, marker_definitions, read_markers,
                                    resolved_landmarks)
from shoulder_mj.kinematics.gh_estimation import (estimate_gh_tracked_scapula, scapula_frame,
                                                  sphere_fit)
from shoulder_mj.kinematics.scaling import scale_to_markers
from shoulder_mj.model.definition import load_model

SETH_2019 = MarkerMapping(
    labels={"ij": "IJ", "aa": "AA", "ts": "TS", "ai": "AI", "gu": "GH", "EpL": "EL"},
    combinations={"centijc7": {"IJ": 0.5, "C7": 0.5}, "centpxt8": {"PX": 0.5, "T8": 0.5},
                  "centelbow": {"EM": 0.5, "EL": 0.5}})
"""The data set's labels (its README) as landmark codes and combinations."""

ESTIMATORS = {
    "tracked": "tracked scapula (humerus from the trial)",
    "model_humerus": "tracked scapula, model's humerus",
    "gu_scaled_humerus": "tracked scapula, humerus scaled with gu",
    "scapula_point": "scapula point alone",
    "functional": "sphere fit of EM, EL in the scapula frame",
}


def trial_estimates(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """`gu` (n, 3) [m] and every estimator's GH (n, 3) for one trial."""
    markers = read_markers(path, SETH_2019)
    definitions = marker_definitions(markers.names, SETH_2019)
    p = resolved_landmarks(markers, definitions)
    without = tuple(m for m in markers.names if m != "GH")
    generic = load_model()
    subject = scale_to_markers(generic, markers.subset(without),
                               {m: definitions[m] for m in without if m in definitions}).model
    with_gu = scale_to_markers(generic, markers, definitions).model.landmarks
    frame = scapula_frame(p["TS"], p["AA"], p["AI"])
    local = np.stack([np.einsum("nji,nj->ni", frame, p[c] - p["TS"]) for c in ("EM", "EL")],
                     axis=1)
    centre, _ = sphere_fit(local)
    lm = subject.landmarks
    in_scapula = scapula_frame(lm["TS"], lm["AA"], lm["AI"]).T @ (lm["GH"] - lm["TS"])
    tracked = [p[c] for c in ("AA", "TS", "AI", "EM", "EL")]
    return p["GH"], {
        "tracked": estimate_gh_tracked_scapula(*tracked, subject),
        "model_humerus": estimate_gh_tracked_scapula(*tracked, subject, (
            np.linalg.norm(lm["GH"] - lm["EM"]), np.linalg.norm(lm["GH"] - lm["EL"]))),
        "gu_scaled_humerus": estimate_gh_tracked_scapula(*tracked, subject, (
            np.linalg.norm(with_gu["GH"] - with_gu["EM"]),
            np.linalg.norm(with_gu["GH"] - with_gu["EL"]))),
        "scapula_point": p["TS"] + frame @ in_scapula,
        "functional": p["TS"] + frame @ centre,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", nargs="?", type=Path, default=Path("../shared/data/seth2019"))
    args = parser.parse_args()
    trials = sorted((args.data / "markers").glob("*.trc"))
    if not trials:
        parser.error(f"no markers/*.trc under {args.data}")
    print("RMS / largest distance to gu [mm] per trial\n")
    print("| trial | frames | " + " | ".join(ESTIMATORS.values()) + " |")
    print("|---|---|" + "---|" * len(ESTIMATORS))
    worst = dict.fromkeys(ESTIMATORS, 0.0)
    for path in trials:
        try:
            gu, estimates = trial_estimates(path)
        except InputFileError as exc:  # the other trials still run
            print(f"| {path.stem} | not read: {exc} |")
            continue
        cells = []
        for name, gh in estimates.items():
            distance = 1e3 * np.linalg.norm(gh - gu, axis=1)
            rms = float(np.sqrt(np.mean(distance**2)))
            worst[name] = max(worst[name], rms)
            cells.append(f"{rms:.1f} / {distance.max():.1f}")
        print(f"| {path.stem} | {gu.shape[0]} | " + " | ".join(cells) + " |")
    print("| worst RMS | | " + " | ".join(f"{v:.1f}" for v in worst.values()) + " |")


if __name__ == "__main__":
    main()
