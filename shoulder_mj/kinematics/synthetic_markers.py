"""Synthetic motion-capture trials with a known answer, for tests and benchmarks of `ik`
(SPEC §4): a subject of other proportions than the model (per-segment scale factors), a
feasible motion of that subject (a rhythm preset), and lab markers placed as weighted
combinations of the subject's landmarks (a ``MarkerMapping``), carried into a laboratory frame,
with Gaussian noise and Scenario 1's soft-tissue artefact (``gh_estimation.soft_tissue_artefact``)
on chosen markers. Clearly synthetic: nothing here is a measurement.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from shoulder_mj.kinematics.gh_estimation import soft_tissue_artefact
from shoulder_mj.kinematics.motion import Motion
from shoulder_mj.io.markers import MarkerMapping, MarkerTrajectories
from shoulder_mj.model.definition import ShoulderModel
from shoulder_mj.kinematics.rhythm import preset_motion
from shoulder_mj.kinematics.scaling import scale_with_factors
from shoulder_mj.model.skeleton import Skeleton

RESEARCH_MARKER_SET = MarkerMapping(
    labels={},
    combinations={"centijc7": {"IJ": 0.5, "C7": 0.5}, "centpxt8": {"PX": 0.5, "T8": 0.5},
                  "centelbow": {"EM": 0.5, "EL": 0.5}})
"""The marker set of a thorax-fixed research data set: IJ, the IJ–C7 and PX–T8 midpoints, AA,
TS, AI, a measured GH centre, EL and the epicondyle midpoint; no clavicle or forearm marker
(``RESEARCH_MARKERS`` lists the labels)."""

RESEARCH_MARKERS: tuple[str, ...] = ("IJ", "centijc7", "centpxt8", "AA", "TS", "AI", "GH", "EL",
                                     "centelbow")


@dataclass(frozen=True, eq=False)
class SyntheticTrial:
    """A trial with its answer: the subject's model and scale factors, the true motion (of that
    model) and the lab markers [m] its ``mapping`` defines."""

    model: ShoulderModel
    factors: dict[str, float]
    motion: Motion
    markers: MarkerTrajectories
    mapping: MarkerMapping


def synthetic_trial(model: ShoulderModel, factors: Mapping[str, float], labels: Sequence[str],
                    mapping: MarkerMapping = MarkerMapping(), *,
                    preset: str = "scapular-abduction", duration: float = 1.0,
                    rate: float = 100.0, elevation_deg: tuple[float, float] = (20.0, 120.0),
                    noise: float = 0.002, artefact_markers: Sequence[str] = (),
                    artefact: tuple[float, float] = (0.01, 0.03), seed: int = 0,
                    lab_frame: bool = True) -> SyntheticTrial:
    """A trial of ``model`` scaled by ``factors`` (body -> factor, SEGMENT bodies), moving by
    ``preset`` between ``elevation_deg`` in ``duration`` [s] at ``rate`` [Hz]; markers
    ``labels`` (landmark codes or ``mapping`` combinations) in a lab frame turned and shifted
    from the thorax (``lab_frame=False``: in the thorax frame, a thorax-fixed trial), plus Gaussian
    ``noise`` [m] per coordinate and the artefact (amplitude range [m]) on ``artefact_markers``;
    ``numpy.random.default_rng(seed)``."""
    subject = scale_with_factors(model, factors, method="synthetic subject").model
    skeleton = Skeleton(subject)
    samples = int(round(duration * rate)) + 1
    motion = preset_motion(preset, duration, samples, skeleton=skeleton,
                           start_elevation=np.radians(elevation_deg[0]),
                           end_elevation=np.radians(elevation_deg[1]))
    definitions = {name: mapping.combinations.get(name, {name: 1.0}) for name in labels}
    codes = tuple(subject.landmarks)
    points = np.array([list(skeleton.landmark_positions(q, codes).values()) for q in motion.q])
    weights = np.array([[definitions[m].get(c, 0.0) for c in codes] for m in labels])
    thorax = np.einsum("mc,nck->nmk", weights, points)
    rng = np.random.default_rng(seed)
    turn = Rotation.from_rotvec([0.1, -0.2, 1.4]).as_matrix()
    lab = thorax @ turn.T + np.array([1.1, 0.6, 1.2]) if lab_frame else thorax
    lab += rng.normal(0.0, noise, lab.shape)
    moving = [labels.index(m) for m in artefact_markers]
    if moving:
        lab[:, moving] += soft_tissue_artefact(motion.time, len(moving), rng, amplitude=artefact)
    markers = MarkerTrajectories(tuple(labels), motion.time, lab, rate)
    return SyntheticTrial(subject, dict(factors), motion, markers, mapping)
