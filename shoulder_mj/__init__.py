"""shoulder_mj: the EPFL scaled-generic shoulder and elbow model (SPEC.md) on Pinocchio, MuJoCo
and ProxSuite.

The names in ``__all__`` are the stable API for scripts (README "Python API"); the command line
is a thin layer over them. Results are frozen dataclasses (SI units, thorax frame: origin IJ,
x lateral, y anterior, z up; angles in radians); nothing prints (but EALS names on stderr the
muscles its EMG lacks), long calls take an optional ``progress`` callback; errors are
`ShoulderModelError` subclasses naming what and where.

    import shoulder_mj as smj
    model = smj.load_model()
    motion = smj.preset_motion("scapular-abduction", duration=3.0, samples=61)
    res = smj.analyze(model, motion)        # res.jrf (n, 3) [N], res.save("out/dir")
"""

from importlib import import_module

from shoulder_mj.errors import (InputFileError, InvalidParameterError, ModelDataError,
                                ShoulderModelError, SolverError)
from shoulder_mj.names import COORDINATES, EMG_MUSCLES, LANDMARKS, MUSCLE_GROUPS

# name -> module: imported on first use (PEP 562), so `import shoulder_mj` and the command line
# start without loading Pinocchio, MuJoCo, SciPy and meshcat for names they do not use
_LAZY = {
    "Analysis": "workflows.analysis", "analyze": "workflows.analysis", "export_model": "export",
    "estimation_errors": "kinematics.gh_estimation",
    "soft_tissue_artefact": "kinematics.gh_estimation", "Motion": "kinematics.motion",
    "RangeWarning": "kinematics.motion", "generate_motion": "kinematics.motion",
    "landmark_trajectories": "kinematics.motion", "read_motion": "kinematics.motion",
    "write_motion": "kinematics.motion", "MarkerTrajectories": "io.markers",
    "read_markers": "io.markers", "write_trc": "io.markers", "ShoulderModel": "model.definition",
    "load_model": "model.definition", "PreparedMarkers": "kinematics.reconstruction",
    "MarkerIK": "kinematics.motion_capture", "complete_markers": "kinematics.motion_capture",
    "motion_from_markers": "kinematics.motion_capture",
    "motion_from_spec": "kinematics.motion_spec", "HillMuscle": "dynamics.musculotendon",
    "PRESETS": "choices", "preset_motion": "kinematics.rhythm",
    "Scaling": "kinematics.scaling", "scale": "kinematics.scaling",
    "Simulation": "forward.simulate", "simulate_motion": "forward.simulate",
    "StudyResult": "workflows.study", "run_study": "workflows.study", "Subject": "model.subject",
    "read_subject": "model.subject", "AnimatedView": "view.animation", "view_model": "view.viz",
    "model_files": "model.files", "synthetic_emg": "workflows.synthetic_emg",
}


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module 'shoulder_mj' has no attribute {name!r}")
    value = getattr(import_module(f".{_LAZY[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__version__ = "0.1.0"

__all__ = [
    # the model and the subject
    "load_model", "ShoulderModel", "Subject", "read_subject", "scale", "Scaling",
    "export_model", "model_files", "view_model", "AnimatedView",
    # motions
    "Motion", "preset_motion", "PRESETS", "generate_motion", "motion_from_spec", "read_motion",
    "write_motion", "landmark_trajectories", "RangeWarning",
    # markers and inverse kinematics
    "MarkerTrajectories", "read_markers", "write_trc", "complete_markers",
    "PreparedMarkers", "motion_from_markers", "MarkerIK",
    "soft_tissue_artefact", "estimation_errors",
    # load sharing, EMG, studies
    "analyze", "Analysis", "synthetic_emg", "run_study", "StudyResult",
    # forward dynamics and muscles
    "simulate_motion", "Simulation", "HillMuscle",
    # names and errors
    "COORDINATES", "LANDMARKS", "MUSCLE_GROUPS", "EMG_MUSCLES",
    "ShoulderModelError", "ModelDataError", "InputFileError", "InvalidParameterError",
    "SolverError",
]
