"""Motion capture in, end to end (issue 12): speed and accuracy of `ik` on one core.

Synthetic trials (``kinematics.synthetic_markers``): a subject scaled thorax 1.08, clavicle
1.05, scapula 0.92, humerus 1.10 from the generic model; the scapular-abduction preset, 20 ->
120° in 9.99 s at 100 Hz (1000 frames); 2 mm Gaussian noise per coordinate; then 1-3 cm
soft-tissue artefacts (Scenario 1's sinusoids) on chosen markers. Two marker sets: the
thorax-fixed research set (IJ, IJ-C7 and PX-T8 midpoints, AA, TS, AI, measured GH, EL, the
epicondyle midpoint; no forearm) and the ISB set (IJ PX C7 T8 SC AC AA EM EL US RS, GH, TS, AI
estimated). Timed from the TRC file on disk to the smoothed motion: read, scale from the markers
(``--scale auto``), gap filling, low-pass with the cut-off by residual analysis per coordinate
(``--filter auto``), thorax pose, GH estimation, multi-segment optimisation, smoothing of q at
6 Hz and derivatives (``IKResult.motion``). Errors: scapula and humerus orientation against the
true motion (angle of the relative rotation), scale factors against the subject's.

Run: OPENBLAS_NUM_THREADS=1 taskset -c 0 python benchmarks/mocap_pipeline.py
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from shoulder_mj.kinematics.reconstruction import prepare_markers, reconstruct  # noqa: E402
from shoulder_mj.io.markers import MarkerMapping, marker_definitions, read_markers, write_trc  # noqa: E402
from shoulder_mj.model.definition import load_model  # noqa: E402
from shoulder_mj.kinematics.scaling import scale_to_markers  # noqa: E402
from shoulder_mj.model.skeleton import Skeleton  # noqa: E402
from shoulder_mj.kinematics.synthetic_markers import (RESEARCH_MARKER_SET, RESEARCH_MARKERS,  # noqa: E402
                                                      synthetic_trial)

FACTORS = {"thorax": 1.08, "clavicle": 1.05, "scapula": 0.92, "humerus": 1.1, "ulna": 1.0,
           "radius": 1.0}
ISB = ("IJ", "PX", "C7", "T8", "SC", "AC", "AA", "EM", "EL", "US", "RS")
CASES = (
    ("research set, 2 mm noise", RESEARCH_MARKERS, RESEARCH_MARKER_SET, ()),
    ("research set, + 1-3 cm on AA TS AI", RESEARCH_MARKERS, RESEARCH_MARKER_SET,
     ("AA", "TS", "AI")),
    ("ISB set, 2 mm noise", ISB, MarkerMapping(), ()),
    ("ISB set, + 1-3 cm on AC AA EM EL", ISB, MarkerMapping(), ("AC", "AA", "EM", "EL")),
)


def orientation_error(skeleton: Skeleton, q: np.ndarray, truth: Skeleton, truth_q: np.ndarray,
                      body: str) -> tuple[float, float]:
    """RMS and max angle [deg] between reconstructed and true ``body`` orientations."""
    frame = skeleton.pin_model.getFrameId(body)

    def rotation(sk: Skeleton, qi: np.ndarray) -> Rotation:
        sk.landmark_positions(qi, ("GH",))
        return Rotation.from_matrix(sk.pin_data.oMf[frame].rotation)

    angles = np.degrees([(rotation(skeleton, a).inv() * rotation(truth, b)).magnitude()
                         for a, b in zip(q, truth_q)])
    return float(np.sqrt(np.mean(angles**2))), float(angles.max())


def main() -> None:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    print(f"load average before: {os.getloadavg()[0]:.1f} (2 cores)", file=sys.stderr)
    generic = load_model()
    folder = Path(tempfile.mkdtemp())
    print("| trial | frames | total [s] | frames/s | filter [s] | IK [s] | not converged | "
          "scapula rms / max [deg] | humerus rms / max [deg] | scale error thorax, scapula, "
          "humerus [%] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for label, labels, mapping, artefact in CASES:
        trial = synthetic_trial(generic, FACTORS, labels, mapping, duration=9.99,
                                artefact_markers=artefact, seed=0)
        path = folder / "trial.trc"
        write_trc(path, trial.markers, units="mm")
        start = time.perf_counter()
        markers = read_markers(path)
        scaling = scale_to_markers(generic, markers, marker_definitions(markers.names, mapping))
        skeleton = Skeleton(scaling.model)
        filtering = time.perf_counter()
        prepared = prepare_markers(markers, skeleton, mapping=mapping, cutoff="auto")
        filtering = time.perf_counter() - filtering
        solving = time.perf_counter()
        result = reconstruct(prepared, skeleton).result
        solving = time.perf_counter() - solving
        motion = result.motion(skeleton)
        total = time.perf_counter() - start
        truth = Skeleton(trial.model)
        scapula = orientation_error(skeleton, motion.q, truth, trial.motion.q, "scapula")
        humerus = orientation_error(skeleton, motion.q, truth, trial.motion.q, "humerus")
        scale = [100 * (np.mean(scaling.body_scalings[b].factors) / FACTORS[b] - 1)
                 for b in ("thorax", "scapula", "humerus")]
        n = result.time.size
        print(f"| {label} | {n} | {total:.2f} | {n / total:.0f} | {filtering:.2f} | "
              f"{solving:.2f} | {int((~result.converged).sum())} | {scapula[0]:.1f} / "
              f"{scapula[1]:.1f} | {humerus[0]:.1f} / {humerus[1]:.1f} | "
              + ", ".join(f"{e:+.1f}" for e in scale) + " |")
    print(f"load average after: {os.getloadavg()[0]:.1f}", file=sys.stderr)


if __name__ == "__main__":
    main()
