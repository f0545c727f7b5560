"""Browser views of postures, motions and results (issue 15): the glue between the package's
files and results and the meshcat scenes of ``shoulder_mj.view.animation``."""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Protocol

import numpy as np

from shoulder_mj.dynamics.loadsharing import LoadSharingResult
from shoulder_mj.view.animation import AnimatedView, MotionScene, animate
from shoulder_mj.errors import InputFileError, InvalidParameterError
from shoulder_mj.kinematics.motion import Motion
from shoulder_mj.model.definition import ShoulderModel, load_model
from shoulder_mj.names import COORDINATES
from shoulder_mj.kinematics.scaling import Scaling, model_of
from shoulder_mj.model.skeleton import Skeleton



class AnalysisRun(Protocol):
    """What a view needs of an analysis (``workflows.analysis.Analysis`` is one): the model, its
    strings per group and the load-sharing solution."""

    model: ShoulderModel
    strings: dict[str, int] | int | None
    result: LoadSharingResult

CONSTRAINT_TOLERANCE = 1e-6
"""|Φ| (dimensionless, Eq 2.10) beyond which a posture is said to be off the ribcage."""


def posture_report(skeleton: Skeleton, q: np.ndarray) -> tuple[bool, str]:
    """Whether posture q [rad] is feasible (both scapulothoracic constraints within
    CONSTRAINT_TOLERANCE, every coordinate in its range) and a one-line account of it."""
    from shoulder_mj.kinematics.motion import range_violations

    levels = skeleton.constraints(q)
    problems = range_violations(skeleton, np.zeros(1), np.atleast_2d(q))
    text = f"Φ_TS = {levels[0]:+.2e}, Φ_AI = {levels[1]:+.2e}"
    if np.max(np.abs(levels)) > CONSTRAINT_TOLERANCE:
        problems.insert(0, f"the scapula is off the ribcage ({text}, tolerance "
                           f"{CONSTRAINT_TOLERANCE:g}; `shoulder-mj motion` makes feasible "
                           "postures)")
    if problems:
        return False, "posture NOT feasible: " + "; ".join(problems)
    return True, f"posture feasible: {text}, every coordinate within its range"


def view(mjcf_path: str | Path, q: np.ndarray, html: str | Path | None = None,
         title: str = "shoulder_mj posture", bones: str = "auto") -> AnimatedView:
    """A still of posture q [rad]: written to `html` when given, else served live; `bones` as
    in ``animation.animate``."""
    scene = MotionScene(np.zeros(1), np.atleast_2d(np.asarray(q, dtype=float)), title=title)
    result = animate(mjcf_path, scene, live=html is None, bones=bones)
    if html is not None:
        result.save_html(html)
    return result


def scene_of_analysis(result, model: ShoulderModel, title: str) -> MotionScene:
    """The motion of a load-sharing result with its string tensions and GH reaction."""
    groups = [name.rsplit("_", 1)[0] for name in result.string_names]
    counts = {g: groups.count(g) for g in set(groups)}
    max_forces = np.array([model.muscles[g].max_isometric_force / counts[g] for g in groups])
    return MotionScene(result.time, result.q, tuple(result.string_names), result.forces,
                       max_forces, result.joint_reaction, title=title)


def scene_of_simulation(run, mjcf_path: str | Path, model: ShoulderModel,
                        counts: dict[str, int], title: str) -> MotionScene:
    """The motion of a forward simulation (`simulate.GHRun` on the MJCF at `mjcf_path`) with
    its muscle tensions (`counts` strings per group, as simulated), the force of the scapula on
    the humerus and, with the six-DOF joint, the head translations."""
    import mujoco

    mj_model = mujoco.MjModel.from_xml_path(str(mjcf_path))
    positions = run.result.positions
    q = np.column_stack([positions[:, mj_model.joint(c).qposadr[0]] for c in COORDINATES])
    translations = None
    if run.gh == "6dof":
        translations = np.column_stack([positions[:, mj_model.joint(c).qposadr[0]]
                                        for c in ("gh_tx", "gh_ty", "gh_tz")])
    groups = [n.rsplit("_", 1)[0] for n in run.string_names]
    max_forces = np.array([model.muscles[g].max_isometric_force / counts[g] for g in groups])
    return MotionScene(run.result.time, q, tuple(run.string_names), run.result.tensions,
                       max_forces, run.joint_force, translations, title)


def scene_from_files(model: ShoulderModel, motion: str | Path, forces: str | Path | None = None,
                     reaction: str | Path | None = None, hht: str | Path | None = None,
                     title: str | None = None) -> MotionScene:
    """A scene from files: a motion (.mot with the 11 coordinates, e.g. from `motion`, `ik`,
    or `analyze`'s muscle_forces.sto), string tensions (a .sto with `<group>_<k>` columns:
    `analyze` or `simulate` muscle_forces.sto), the GH reaction (`analyze` joint_reaction.sto
    jrf_x/y/z or `simulate` contact.sto force_x/y/z) and head translations (`simulate` hht.sto).
    Every file is resampled onto the motion's time."""
    from shoulder_mj.io.storage import in_radians, read_storage

    storage = read_storage(motion)
    missing = [c for c in COORDINATES if c not in storage.columns]
    if missing:
        raise InputFileError(f"{motion}: a motion needs the coordinate columns; missing "
                             f"{', '.join(missing)}")
    time = storage.time
    angles = in_radians(storage, COORDINATES)
    q = np.column_stack([angles.column(c) for c in COORDINATES])
    string_names, string_forces, max_forces = (), None, None
    if forces is not None:
        table = read_storage(forces)
        string_names = tuple(c for c in table.columns
                             if c.rsplit("_", 1)[0] in model.muscles and c.rsplit("_", 1)[-1]
                             .isdigit())
        if not string_names:
            raise InputFileError(f"{forces}: no string column (<group>_<k>, e.g. "
                                 "deltoid_acromial_1)")
        string_forces = _resampled(table, string_names, time, forces)
        groups = [n.rsplit("_", 1)[0] for n in string_names]
        max_forces = np.array([model.muscles[g].max_isometric_force / groups.count(g)
                               for g in groups])
    reaction_forces = None
    if reaction is not None:
        table = read_storage(reaction)
        for names in (("jrf_x", "jrf_y", "jrf_z"), ("force_x", "force_y", "force_z")):
            if all(c in table.columns for c in names):
                reaction_forces = _resampled(table, names, time, reaction)
                break
        else:
            raise InputFileError(f"{reaction}: no reaction columns (jrf_x, jrf_y, jrf_z or "
                                 "force_x, force_y, force_z)")
    translations = None
    if hht is not None:
        table = read_storage(hht)
        names = tuple(c for c in table.columns if c != "time")[:3]
        if len(names) < 3:
            raise InputFileError(f"{hht}: expected three translation columns after time")
        translations = _resampled(table, names, time, hht)
    return MotionScene(time, q, string_names, string_forces, max_forces, reaction_forces,
                       translations, title or Path(motion).stem)


def _resampled(table, columns, time: np.ndarray, path) -> np.ndarray:
    """Columns of a storage at `time` (linear interpolation; NaN outside its time span)."""
    if table.time.size < 1:
        raise InputFileError(f"{path}: no rows")
    return np.column_stack([np.interp(time, table.time, table.column(c), left=np.nan,
                                      right=np.nan) for c in columns])


def write_run_pages(out: str | Path, mjcf_path: str | Path, scene: MotionScene, title: str,
                    settings: dict, summary: dict, files: dict[str, Path],
                    figures: Callable[[], dict[str, Path]], magnify: float = 1.0
                    ) -> dict[str, Path]:
    """A run's figures (`figures()`, drawn in a forked process on another core while the
    animated view.html is written here), then report.html over all of them."""
    from shoulder_mj.io.forked import forked
    from shoulder_mj.view.report import REPORT_FILE, write_report

    out = Path(out)
    drawing = forked(figures, "figures")
    pages = {"view.html": animate(mjcf_path, scene, magnify=magnify).save_html(
        out / "view.html")}
    pages.update(drawing())
    pages[REPORT_FILE] = write_report(out, title, settings, summary, {**files, **pages})
    return pages


def view_model(model: ShoulderModel | Scaling | None = None, *, posture: np.ndarray | None = None,
               motion: Motion | None = None, forces: AnalysisRun | None = None,
               strings: dict[str, int] | int | None = None, title: str | None = None,
               live: bool = False) -> AnimatedView:
    """The model (default: the generic one) in the browser (docs/views.md): a still of
    `posture` (11 coordinates [rad], default rest), the animation of `motion`, or of an
    `analyze` result (`forces`: its motion, string tensions and GH reaction). `.save_html(path)`
    writes a self-contained page; live=True serves it (`.url()`, `.close()`)."""
    from shoulder_mj.export import MJCF_FILE, export_model

    model = model_of(model) if model is not None else load_model()
    if sum(x is not None for x in (posture, motion, forces)) > 1:
        raise InvalidParameterError("give one of posture, motion or forces")
    if forces is not None:
        scene = scene_of_analysis(forces.result, forces.model,
                                  title or f"{forces.result.method} analysis")
        strings = forces.strings
    elif motion is not None:
        scene = MotionScene(motion.time, motion.q, title=title or "shoulder_mj motion")
    else:
        q = np.zeros(len(COORDINATES)) if posture is None else np.asarray(posture, float)
        if q.shape != (len(COORDINATES),):
            raise InvalidParameterError(f"posture must have {len(COORDINATES)} coordinates, "
                                        f"got shape {q.shape}")
        scene = MotionScene(np.zeros(1), q[None], title=title or "shoulder_mj posture")
    with tempfile.TemporaryDirectory() as folder:
        mjcf = export_model(model, folder, strings, formats=("mjcf",))[MJCF_FILE]
        return animate(mjcf, scene, live=live)
