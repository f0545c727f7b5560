"""Load sharing along a motion as one call (`shoulder_mj.analyze`, `shoulder-mj analyze`):
inverse dynamics, SLS or EALS, GH joint reaction and stability (SPEC §2); files and columns in
docs/loadsharing.md."""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shoulder_mj.choices import METHODS
from shoulder_mj.errors import InputFileError, InvalidParameterError, SolverError
from shoulder_mj.export import MJCF_FILE, export_model
from shoulder_mj.kinematics.motion import Motion, admissible_motion
from shoulder_mj.dynamics.loadsharing import (LoadSharing, LoadSharingResult, check_excitations,
                                              emg_tendon_forces, reserves_can_help, string_lengths)
from shoulder_mj.model.definition import ShoulderModel
from shoulder_mj.model.muscle_paths import MusclePaths
from shoulder_mj.names import EMG_MUSCLES, MUSCLE_GROUPS
from shoulder_mj.kinematics.scaling import Scaling, model_of
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.io.storage import Storage, read_storage, write_storage

STD_SUFFIX = "_std"


@dataclass(frozen=True, eq=False)
class Analysis:
    """Load sharing along a motion (SPEC §2). Thorax frame (origin IJ, x lateral, y anterior,
    z up); N, N m, s, rad.

    jrf (n, 3) [N]: the GH joint reaction, the force on the humerus from the scapula;
    muscle_forces (n, n_strings) [N]: string tensions, `string_names` order; summary: the
    numbers of summary.json; jrf_sensitivity (n, 2) [N]: the JRF magnitude with the EMG at +1σ
    and -1σ (first order, Eq 4.8; EALS with σ columns only, else None); result: every array
    of the solution (`LoadSharingResult`); failures: frames without a solution (their rows
    are NaN); reserves: solved with reserve torques. `save(directory)` writes what
    `shoulder-mj analyze` writes, and refuses (writes nothing) while frames failed.
    """

    model: ShoulderModel
    strings: dict[str, int] | int | None
    result: LoadSharingResult
    jrf_sensitivity: np.ndarray | None = None
    reserves: bool = False

    @property
    def time(self) -> np.ndarray:
        """(n,) [s]."""
        return self.result.time

    @property
    def jrf(self) -> np.ndarray:
        """(n, 3) [N], thorax frame."""
        return self.result.joint_reaction

    @property
    def muscle_forces(self) -> np.ndarray:
        """(n, n_strings) [N]."""
        return self.result.forces

    @property
    def string_names(self) -> tuple[str, ...]:
        return self.result.string_names

    @property
    def summary(self) -> dict:
        """summary.json as a dict (degrees and % body weight for people)."""
        return self.result.summary()

    @property
    def failures(self) -> list[tuple[int, float, str]]:
        """(frame index, time [s], reason) of every frame without a solution."""
        return self.result.failures

    def save(self, directory: str | Path, plots: bool = True, title: str | None = None,
             settings: dict | None = None, reserves_option: str = "reserves=True"
             ) -> dict[str, Path]:
        """model/ (the exported model analysed), muscle_forces.sto, group_forces.sto,
        joint_reaction.sto, summary.json, sensitivity.sto (EALS with σ) and, with plots,
        jrf.png, group_forces.png, glenoid_stability.png, the animated view.html and
        report.html (titled `title`, listing `settings`); returns the result files' paths.
        A SolverError, and nothing written, if frames failed (no NaN files; the message
        suggests `reserves_option` where reserve torques would help)."""
        if self.failures:
            failures = self.failures
            listed = "; ".join(f"frame {i} (t = {t:g} s): {r}" for i, t, r in failures[:3])
            raise SolverError(f"{len(failures)} of {self.time.size} frames failed "
                              f"({listed}{' ...' if len(failures) > 3 else ''}); nothing "
                              f"written to {directory}"
                              + (f"; {reserves_option} lets such a motion finish"
                                 if reserves_can_help(failures, self.reserves) else ""))
        out = Path(directory)
        mjcf = export_model(self.model, out / "model", self.strings)[MJCF_FILE]
        if self.jrf_sensitivity is not None:
            write_storage(out / "sensitivity.sto", Storage(
                ("time", "jrf_plus", "jrf_minus"),
                np.column_stack([self.time, self.jrf_sensitivity]), False, "sensitivity",
                {"units": "N; JRF magnitude for EMG at +1 and -1 sigma, first order (Eq 4.8)"}))
        files = self.result.write(out)
        if plots:
            from shoulder_mj.view.viz import scene_of_analysis, write_run_pages

            title = title or f"{self.result.method} analysis"
            files.update(write_run_pages(out, mjcf, scene_of_analysis(self.result, self.model,
                                                                      title),
                                         title, settings or {}, self.summary, files,
                                         lambda: self.result.plot(out)))
        return files


def muscle_paths(model: ShoulderModel, strings: dict[str, int] | int | None = None
                 ) -> MusclePaths:
    """The string paths of the model's MJCF export (3-DOF GH), loaded as `export` writes it."""
    with tempfile.TemporaryDirectory() as folder:
        files = export_model(model, folder, strings, mesh_dir=None)
        return MusclePaths.from_file(files[MJCF_FILE])


def _excitations(storage: Storage, time: np.ndarray, where: str) -> tuple[dict, dict]:
    """Excitations u (and their σ, from `<group>_std` columns) interpolated onto the motion's
    time base [s], each a known muscle group with finite values in [0, 1] (check_excitations);
    muscles without excitations are named on stderr."""
    if "time" not in storage.columns:
        raise InputFileError(f"{where}: no 'time' column; columns: {', '.join(storage.columns)}")
    t = storage.time
    if t.size < 2 or t[0] > time[0] + 1e-9 or t[-1] < time[-1] - 1e-9:
        raise InputFileError(f"{where}: excitations cover {t[0]:g}..{t[-1]:g} s but the motion "
                             f"runs {time[0]:g}..{time[-1]:g} s")
    groups = [c for c in storage.columns if c != "time" and not c.endswith(STD_SUFFIX)]
    unknown = [g for g in groups if g not in MUSCLE_GROUPS]
    if unknown:
        raise InputFileError(f"{where}: excitations of unknown muscle group(s) "
                             f"{', '.join(unknown)}; known: {', '.join(MUSCLE_GROUPS)}")
    try:
        check_excitations(t, {g: storage.column(g) for g in groups})
    except InvalidParameterError as exc:
        raise InputFileError(f"{where}: {exc}") from None
    absent = [m for m in EMG_MUSCLES if m not in groups]
    if absent:
        print(f"EALS: {where} has no excitations of {', '.join(absent)}: their forces come "
              "from the SLS criterion alone", file=sys.stderr)
    values = {g: np.interp(time, t, storage.column(g)) for g in groups}
    spread = {g: np.interp(time, t, storage.column(g + STD_SUFFIX)) for g in groups
              if g + STD_SUFFIX in storage.columns}
    return values, spread


def analyze(model: ShoulderModel | Scaling, motion: Motion, *, method: str = "sls",
            load_kg: float = 0.0, emg: str | Path | Storage | None = None,
            epsilon: float | None = None, per_frame_epsilon: bool = False,
            stability: bool = True, reserves: bool = False,
            strings: dict[str, int] | int | None = None, strength: str = "force-length",
            project: bool = False,
            progress: Callable[[int, int], None] | None = None) -> Analysis:
    """Muscle forces, GH joint reaction and stability along `motion` (SPEC §2).

    method "sls" (Eq 2.12) or "eals" (Eq 6.6) with `emg` excitations: a .sto path or a
    `Storage` (`shoulder-mj emg process`, `synthetic_emg`) of time [s], u in [0, 1] per muscle
    group and optional `<group>_std` columns (σ over trials); load_kg [kg] held in the hand;
    epsilon: EALS ε (None: the smallest feasible, per frame with per_frame_epsilon); stability:
    the GH cone; reserves: a reserve torque per coordinate; strings per muscle group (None:
    the data file's); strength: the strings' strength at their length or constant (Eq 2.12 as
    printed; dynamics/loadsharing.py); project: solve the scapula onto the thorax first instead
    of refusing a motion beyond |Φ| PHI_TOLERANCE (`admissible_motion`, the check
    `shoulder-mj analyze` applies); progress(done, total) after each frame. Frames without a
    solution are NaN rows named in `Analysis.failures` (nothing is raised for them;
    `Analysis.save` refuses to write them)."""
    if method not in METHODS:
        raise InvalidParameterError(f"unknown method {method!r}; choose sls or eals")
    if (method == "eals") != (emg is not None):
        raise InvalidParameterError("method eals needs EMG excitations (--emg), and EMG "
                                    "excitations need method eals (--method eals)")
    if not (np.isfinite(load_kg) and load_kg >= 0):
        raise InvalidParameterError(f"load_kg must not be negative, got {load_kg}")
    model = model_of(model)
    skeleton = Skeleton(model)
    motion = admissible_motion(skeleton, motion, project)
    paths = muscle_paths(model, strings)
    sharing = LoadSharing(model, paths, skeleton, hand_load_kg=load_kg, stability=stability,
                          reserves=reserves, strength=strength)
    arrays = (motion.time, motion.q, motion.qdot, motion.qddot)
    if emg is None:
        return Analysis(model, strings, sharing.sls(*arrays, strict=False, progress=progress),
                        reserves=reserves)
    where = str(emg) if isinstance(emg, (str, Path)) else "excitations"
    storage = read_storage(emg) if isinstance(emg, (str, Path)) else emg
    u, sigma = _excitations(storage, motion.time, where)
    lengths = string_lengths(paths, motion.q)
    tendon = emg_tendon_forces(model, motion.time, paths.string_names, lengths, u)
    result = sharing.eals(*arrays, tendon, epsilon, per_frame=per_frame_epsilon, strict=False,
                          progress=progress)
    if not sigma:
        return Analysis(model, strings, result, reserves=reserves)
    bands = []
    for sign in (1.0, -1.0):
        moved = {g: np.clip(u[g] + sign * sigma.get(g, 0.0), 0.0, 1.0) for g in u}
        shifted = emg_tendon_forces(model, motion.time, paths.string_names, lengths, moved)
        bands.append(result.jrf + sharing.sensitivity(result, tendon,
                                                      shifted.forces - tendon.forces).jrf)
    return Analysis(model, strings, result, np.column_stack(bands), reserves)
