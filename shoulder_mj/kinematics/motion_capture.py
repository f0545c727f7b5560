"""A marker trial to a motion as one call (`shoulder_mj.motion_from_markers`, `shoulder-mj ik`):
read, fill gaps, low-pass, thorax pose, GH/TS/AI estimation (Eq 4.3–4.5), multi-segment IK
(Eq 4.6) and its ±1σ bands (Eq 4.8); files in docs/kinematics.md."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shoulder_mj.choices import CLAVICLE_ROTATIONS, GH_ESTIMATORS
from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.kinematics.multisegment_ik import IK_LANDMARKS, IKResult, humerothoracic_elevation
from shoulder_mj.kinematics.reconstruction import PreparedMarkers, prepare_markers, reconstruct
from shoulder_mj.kinematics.motion import Motion, write_motion
from shoulder_mj.io.markers import MarkerTrajectories, read_marker_mapping, read_markers, write_trc
from shoulder_mj.model.definition import ShoulderModel
from shoulder_mj.names import COORDINATES
from shoulder_mj.io.figures import plot_coordinates
from shoulder_mj.kinematics.rhythm import clavicle_axial_rotation
from shoulder_mj.kinematics.scaling import Scaling, skeleton_of
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.io.storage import Storage, write_storage
from shoulder_mj.io.textfiles import read_toml



@dataclass(frozen=True, eq=False)
class MarkerIK:
    """A reconstructed marker trial (SPEC §4), thorax frame, SI units.

    motion: time [s], q [rad] and its derivatives; markers: the trial as read (lab frame [m]);
    prepared: the filtered and completed markers, thorax pose, cut-offs [Hz] and GH estimate;
    result: the per-frame IK (`IKResult`: residuals [m], iterations, max |Φ|); bands (n, 11)
    [rad]: ±1σ of q for a marker uncertainty of sensitivity_sigma [m] (None when not asked).
    `save(path)` writes what `shoulder-mj ik --out path` writes."""

    motion: Motion
    markers: MarkerTrajectories
    prepared: PreparedMarkers
    result: IKResult
    bands: np.ndarray | None
    sensitivity_sigma: float | None

    @property
    def residuals(self) -> np.ndarray:
        """(n, k) [m]: distance of each IK marker (`result.markers`) to its target."""
        return self.result.residuals

    def save(self, path: str | Path, landmarks: str | Path | None = None, plots: bool = True
             ) -> dict[str, Path]:
        """The .mot at `path`, `<stem>_residuals.sto` (thorax-fit and landmark residuals [m]),
        `<stem>_sensitivity.sto` (q ∓ 1σ, with bands), with plots `<stem>.png`, and with
        `landmarks` the completed markers as a TRC (lab frame [m]); returns their paths."""
        out = Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        result, prepared = self.result, self.prepared
        write_motion(out, self.motion, name="shoulder_mj ik")
        files = {"motion": out, "residuals": out.with_name(out.stem + "_residuals.sto")}
        labels = (*prepared.pose.markers, *result.markers)
        write_storage(files["residuals"], Storage(("time", *labels), np.column_stack(
            [result.time, prepared.pose.residuals, result.residuals]), False,
            "shoulder_mj ik marker residuals", {"units": "m (distance model - marker)"}))
        if landmarks is not None:
            files["landmarks"] = Path(landmarks)
            write_trc(files["landmarks"], prepared.lab)
        if self.bands is not None:
            files["sensitivity"] = out.with_name(out.stem + "_sensitivity.sto")
            columns = [f"{c}_{side}" for side in ("lower", "upper") for c in COORDINATES]
            write_storage(files["sensitivity"], Storage(("time", *columns), np.column_stack(
                [result.time, result.q - self.bands, result.q + self.bands]), False,
                "shoulder_mj ik sensitivity", {"sigma_m": repr(self.sensitivity_sigma),
                                               "units": "rad (q -/+ 1 sigma, Eq 4.8)"}))
        if plots:
            files["plot"] = plot_coordinates(self.motion, out.with_suffix(".png"), self.bands)
        return files


def read_weights(path: str | Path, known: Sequence[str] = IK_LANDMARKS) -> dict[str, float]:
    """``[weights]`` of a TOML file: marker (a landmark code of ``known``, or a combination
    label of the mapping) = weight (≥ 0; others keep 1)."""
    path = Path(path)
    table = read_toml(path, "weights").get("weights")
    if not isinstance(table, dict):
        raise InputFileError(f"{path}: no [weights] table of landmark = weight")
    for code, weight in table.items():
        if code not in known:
            raise InputFileError(f"{path}: [weights] {code!r} is not an IK landmark; known: "
                                 + ", ".join(dict.fromkeys(known)))
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) or weight < 0:
            raise InputFileError(f"{path}: [weights] {code} must be a number >= 0, "
                                 f"got {weight!r}")
    return {code: float(weight) for code, weight in table.items()}


def complete_markers(model: Skeleton | ShoulderModel | Scaling,
                     markers: str | Path | MarkerTrajectories, *,
                     mapping: str | Path | Mapping[str, str] | None = None,
                     cutoff: float | str | None = "auto", max_gap: int = 10,
                     gh_estimator: str = GH_ESTIMATORS[0]) -> PreparedMarkers:
    """The first half of `motion_from_markers`: read (and rename by `mapping`), fill gaps of up
    to max_gap frames, low-pass (cutoff [Hz], "auto" or None), fit the thorax pose and estimate
    whichever of GH, TS, AI is missing (GH by `gh_estimator`, GH_ESTIMATORS; TS, AI by
    Eq 4.3–4.5); thorax and lab frames [m]."""
    return prepare_markers(_trajectories(markers, mapping), skeleton_of(model), cutoff=cutoff,
                           max_gap_frames=max_gap, gh_estimator=gh_estimator)


def _trajectories(markers: str | Path | MarkerTrajectories,
                  mapping: str | Path | Mapping[str, str] | None) -> MarkerTrajectories:
    """Markers as given, or read from their file with its labels renamed by `mapping`."""
    if isinstance(markers, MarkerTrajectories):
        if mapping is not None:
            raise InvalidParameterError("mapping renames the labels of a marker file; rename "
                                        "MarkerTrajectories yourself")
        return markers
    return read_markers(markers, read_marker_mapping(mapping)
                        if isinstance(mapping, (str, Path)) else mapping)


def motion_from_markers(model: ShoulderModel | Scaling,
                        markers: str | Path | MarkerTrajectories, *,
                        mapping: str | Path | Mapping[str, str] | None = None,
                        weights: str | Path | Mapping[str, float] | None = None,
                        cutoff: float | str | None = "auto", max_gap: int = 10,
                        gh_estimator: str = GH_ESTIMATORS[0],
                        clavicle_rotation: str = CLAVICLE_ROTATIONS[0],
                        sensitivity: float | None = None,
                        smooth: float | None = None,
                        smooth_derivatives: float | None = None,
                        progress: Callable[[int, int], None] | None = None) -> MarkerIK:
    """Reconstruct a marker trial (.trc/.c3d path, or trajectories in [m]) on `model`.

    mapping: lab label -> landmark code (a TOML path or a dict); weights: landmark -> weight
    (TOML [weights] or a dict); cutoff: low-pass [Hz], "auto" (residual analysis) or None;
    max_gap: longest gap filled [frames]; gh_estimator: GH without a GH marker, "trial-model"
    (the whole trial and model) or "per-frame" (Eq 4.3-4.5); clavicle_rotation:
    sc_axial_rotation held at the Ludewig "rhythm" of the measured elevation (default) or at
    "zero";
    sensitivity: marker uncertainty σ [m] for ±1σ bands; smooth: low-pass cut-off [Hz]
    of q (`smooth_motion`, default its 6 Hz, 0: none; `ik --smooth`); smooth_derivatives: the
    cut-off [Hz] of the q differentiated for q̇ and q̈ (default the lower of smooth and 4 Hz;
    `ik --smooth-derivatives`);
    progress(done, total) per frame."""
    if clavicle_rotation not in CLAVICLE_ROTATIONS:
        raise InvalidParameterError(f"clavicle_rotation {clavicle_rotation!r}: choose "
                                    + " or ".join(CLAVICLE_ROTATIONS))
    skeleton = skeleton_of(model)
    if isinstance(weights, (str, Path)):
        weights = read_weights(weights)
    markers = _trajectories(markers, mapping)
    prepared = complete_markers(skeleton, markers, cutoff=cutoff, max_gap=max_gap,
                                gh_estimator=gh_estimator)
    rotation = None
    if clavicle_rotation == "rhythm":
        rotation = clavicle_axial_rotation(skeleton,
                                           humerothoracic_elevation(prepared.landmarks, skeleton))
    reconstruction = reconstruct(prepared, skeleton, weights=weights,
                                 clavicle_axial_rotation=rotation,
                                 sensitivity_sigma=sensitivity, progress=progress)
    motion = reconstruction.result.motion(skeleton, smooth, smooth_derivatives)
    return MarkerIK(motion, markers, prepared,
                    reconstruction.result, reconstruction.bands, sensitivity)
