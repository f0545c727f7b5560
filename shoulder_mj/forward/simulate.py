"""The thesis's forward-dynamics scenario (SPEC §6, ch. 3): a standard motion driven by the GH
muscles (`shoulder_mj.forward.tracking`) with the six-DOF GH joint, and the same with the ideal ball
joint (3-DOF export) for comparison; storage files, a JSON summary and plots.

Choices (docs/contact.md, "Scenario"): the models are compiled in memory from the
exporter with joint limits disabled (the elbow's extended posture is its lower limit, whose
constraint force would spoil the prescribed joints' computed torque); an optional hand load is a
point mass welded to the radius at the grip centre (`inverse_dynamics.hand_point`), so it adds
weight and inertia; the cartilage damping is 1e6 Pa s/m (`SCENARIO_CONTACT`): the muscle-driven
arm lets the head move with an effective mass of 0.83 kg, for which docs/contact.md's 5e6 Pa s/m
is beyond the explicit stability limit of the 1 ms step (at these speeds the viscous pressure is
a few kPa either way). Both models run by default (`--gh both`): the 3-DOF run costs half the
six-DOF one and gives the thesis's comparison.
"""

from __future__ import annotations

import json
import time as clock
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from shoulder_mj.choices import CONTROL_PERIOD, GH_CHOICES, SCENARIO_ELEMENTS
from shoulder_mj.forward.contact import ContactParameters, HumeralHeadContact
from shoulder_mj.errors import InvalidParameterError
from shoulder_mj.model.mjcf import mjcf_string
from shoulder_mj.forward.forward_dynamics import ForwardResult, package_armature
from shoulder_mj.dynamics.inverse_dynamics import hand_point
from shoulder_mj.kinematics.motion import Motion
from shoulder_mj.model.definition import ShoulderModel, load_model
from shoulder_mj.io.figures import pyplot, save_figure
from shoulder_mj.io.forked import forked, spare_core
from shoulder_mj.kinematics.rhythm import PRESETS, preset_motion
from shoulder_mj.kinematics.scaling import Scaling, model_of
from shoulder_mj.model.skeleton import Skeleton
from shoulder_mj.io.storage import Storage, write_storage
from shoulder_mj.forward.tracking import (GH_MUSCLES, GH_ROTATIONS, TRACKING_RATE,
                                          MuscleTracking, QPStatistics, gh_orientation_error)

SCENARIO_CONTACT = ContactParameters(damping=1e6, elements=SCENARIO_ELEMENTS)
"""Cartilage of the scenario (module docstring): docs/contact.md's layer with 1e6 Pa s/m damping
and 5000 head elements (force error 0.33 % at the arm weight, 0.05 % at 370 N; an evaluation
costs about as much as with 1250 elements, ~0.25 ms in the run)."""

REPORT_DEG = (30.0, 60.0, 90.0, 120.0, 150.0)
"""Humerothoracic elevations [deg] of the summary's contact forces."""
PRESSURE_DEG = (30.0, 60.0, 90.0)
"""... of its maximum pressures and strains (the thesis's, SPEC §6)."""
MAP_DEG = (30.0, 60.0, 90.0, 120.0)
"""... of the pressure maps."""
REACH_TOLERANCE_DEG = 0.25
"""How far short of an elevation [deg] the motion's highest sample may stay for it to count as
reached (the end of a 150° preset, tracked to ~1e-3 rad)."""
HHT_AXES = ("inferior_superior", "posterior_anterior", "lateral_medial")
GRAVITY = 9.81


@dataclass(frozen=True)
class ScenarioOptions:
    """What to simulate: a motion preset (`rhythm.PRESETS`) over `duration` [s]; gh: "6dof",
    "3dof" or "both"; strings per muscle group (None: the data file's); load_kg [kg] held in
    the hand; the controlled muscle groups and the controller's constants (forward/tracking.py;
    stability_margin None: no cone, the labrum and capsule of `contact` hold the head;
    control_period [s]: the tension QP solved every that many seconds, held in between,
    `choices.CONTROL_PERIOD`); record_every: steps between recorded samples (1 ms steps); window
    (start, end) [s]: simulate only that part of the motion (starting from the head seated there),
    e.g. for quick checks."""

    motion: str = "scapular-abduction"
    duration: float = 7.2
    gh: str = "both"
    strings: int | None = None
    load_kg: float = 0.0
    muscles: tuple[str, ...] = GH_MUSCLES
    tracking_rate: float = TRACKING_RATE
    stability_margin: float | None = None
    control_period: float = CONTROL_PERIOD
    contact: ContactParameters = field(default_factory=lambda: SCENARIO_CONTACT)
    record_every: int = 10
    window: tuple[float, float] | None = None
    qp_solver: str = "active-set"

    def __post_init__(self):
        if self.motion not in PRESETS:
            raise InvalidParameterError(f"unknown motion '{self.motion}'; known: "
                                        + ", ".join(PRESETS))
        if self.gh not in GH_CHOICES:
            raise InvalidParameterError(f"unknown GH model '{self.gh}'; choose one of "
                                        + ", ".join(GH_CHOICES))
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise InvalidParameterError(f"duration must be positive [s], got {self.duration!r}")
        if not (np.isfinite(self.load_kg) and self.load_kg >= 0):
            raise InvalidParameterError(f"load_kg must be >= 0 [kg], got {self.load_kg!r}")
        if not (np.isfinite(self.control_period) and self.control_period > 0):
            raise InvalidParameterError(f"control_period must be positive [s], got "
                                        f"{self.control_period!r}")
        if isinstance(self.record_every, bool) or not (isinstance(self.record_every, int)
                                                       and self.record_every >= 1):
            raise InvalidParameterError(f"record_every must be an integer >= 1 [steps], got "
                                        f"{self.record_every!r}")
        if self.window is not None and not (len(self.window) == 2
                                            and 0 <= self.window[0] < self.window[1]
                                            <= self.duration):
            raise InvalidParameterError(f"window {self.window!r}: need 0 ≤ start < end ≤ the "
                                        f"duration {self.duration} s")

    @property
    def models(self) -> tuple[str, ...]:
        return ("6dof", "3dof") if self.gh == "both" else (self.gh,)


@dataclass(frozen=True)
class GHRun:
    """One model's simulation. elevation: humerothoracic elevation [rad] per sample;
    joint_force (n, 3) [N]: force the scapula exerts on the humerus, thorax frame (the contact
    force with the six-DOF joint, the ball joint's force otherwise); glenoid_axes (n, 3, 3):
    glenoid frame axes (columns) in the thorax frame; tracking_error (n, 3): q_rd - q_r [rad];
    orientation_error (n,) [rad]; wall_time and cpu_time [s]: wall-clock and process CPU time
    (`time.process_time`) of the integration alone."""

    gh: str
    result: ForwardResult
    elevation: np.ndarray
    string_names: tuple[str, ...]
    joint_force: np.ndarray
    glenoid_axes: np.ndarray
    tracking_error: np.ndarray
    orientation_error: np.ndarray
    wall_time: float
    statistics: QPStatistics
    pressure_maps: dict[float, tuple[np.ndarray, np.ndarray]]
    cpu_time: float

    @property
    def real_time_factor(self) -> float:
        return float((self.result.time[-1] - self.result.time[0]) / self.wall_time)

    @property
    def cpu_real_time_factor(self) -> float:
        """Simulated time over the integration's CPU time (one core)."""
        return float((self.result.time[-1] - self.result.time[0]) / self.cpu_time)


def scenario_model(model: ShoulderModel, six_dof: bool, strings: int | None = None,
                   load_kg: float = 0.0) -> mujoco.MjModel:
    """The exported MJCF (six-DOF GH or 3-DOF) compiled in memory, joint limits disabled, the GH
    armature the package's (package_armature), with a `hand_load` point mass of load_kg [kg]
    welded to the radius at the grip centre."""
    xml = mjcf_string(model, model.string_counts(strings), gh_translations=six_dof)
    spec = mujoco.MjSpec.from_string(xml)
    if load_kg > 0:
        rest = spec.compile()
        data = mujoco.MjData(rest)
        mujoco.mj_kinematics(rest, data)
        radius = rest.body("radius").id
        local = data.xmat[radius].reshape(3, 3).T @ (hand_point(model) - data.xpos[radius])
        spec.body("radius").add_body(name="hand_load", pos=local, mass=load_kg,
                                     ipos=[0.0, 0.0, 0.0], iquat=[1.0, 0.0, 0.0, 0.0],
                                     inertia=[1e-9] * 3, explicitinertial=True)
    mj_model = spec.compile()
    mj_model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
    return package_armature(mj_model)


def scenario_motion(options: ScenarioOptions, skeleton: Skeleton) -> Motion:
    """The preset over options.duration sampled every 20 ms (the spline's knots), or the
    samples of its window (its ends rounded outward to the sampling)."""
    samples = max(51, round(options.duration / 0.02) + 1)
    motion = preset_motion(options.motion, options.duration, samples, skeleton=skeleton)
    if options.window is None:
        return motion
    start, end = options.window
    step = motion.time[1] - motion.time[0]
    keep = (motion.time >= start - step * (1 - 1e-9)) & (motion.time <= end + step * (1 - 1e-9))
    return Motion(motion.time[keep], motion.q[keep], motion.qdot[keep], motion.qddot[keep])


def run_model(mj_model: mujoco.MjModel, model: ShoulderModel, motion: Motion,
              options: ScenarioOptions, gh: str,
              progress: Callable[[int, int], None] | None = None) -> GHRun:
    """Simulate `motion` with the tracking controller on one model (gh: "6dof" or "3dof")."""
    controller = MuscleTracking(mj_model, model, motion, options.muscles, options.tracking_rate,
                                stability_margin=options.stability_margin,
                                control_period=options.control_period,
                                qp_solver=options.qp_solver)
    contact = HumeralHeadContact(model.glenoid, options.contact) if gh == "6dof" else None
    simulation = controller.simulation(contact)
    controller.start(simulation)
    duration = float(motion.time[-1] - motion.time[0])
    started, cpu_started = clock.perf_counter(), clock.process_time()
    result = simulation.run(duration, options.record_every, progress)
    wall, cpu = clock.perf_counter() - started, clock.process_time() - cpu_started
    desired = np.array([controller.desired.sample(t)[0] for t in result.time])
    actual = np.column_stack([result.joint(n) for n in GH_ROTATIONS])
    elevation, axes, rotations = _posture_series(mj_model, controller, result)
    maps = {}
    if contact is not None:
        for degrees, k in _first_reached(elevation, MAP_DEG).items():
            maps[degrees] = glenoid_pressure(contact, result.gh_translation[k], rotations[k])
    return GHRun(gh, result, elevation,
                 tuple(mj_model.actuator(i).name for i in range(mj_model.nu)),
                 result.joint_reaction, axes, desired - actual,
                 gh_orientation_error(desired, actual), wall, controller.statistics, maps, cpu)


def _posture_series(mj_model: mujoco.MjModel, controller: MuscleTracking,
                    result: ForwardResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per sample: humerothoracic elevation [rad], the angle of the humerus's rotation from its
    rest orientation in the thorax frame (the presets rotate the rest humerus about a horizontal
    axis, `rhythm.RhythmMapping.humerus_frame`, so this is their elevation), the glenoid axes in
    the thorax frame and the humerus axes in the glenoid frame."""
    data = mujoco.MjData(mj_model)
    humerus = mj_model.body("humerus").id
    mujoco.mj_kinematics(mj_model, data)
    rest = data.xmat[humerus].reshape(3, 3).copy()
    qpos = [mj_model.joint(n).qposadr[0] for n in result.joint_names]
    turns, axes, rotations = [], [], []
    for positions in result.positions:
        data.qpos[qpos] = positions
        mujoco.mj_kinematics(mj_model, data)
        humerus_axes = data.xmat[humerus].reshape(3, 3)
        turns.append(humerus_axes @ rest.T)
        axes.append(controller.glenoid_in(data))
        rotations.append(axes[-1].T @ humerus_axes)
    return Rotation.from_matrix(np.array(turns)).magnitude(), np.array(axes), np.array(rotations)


def _first_reached(elevation: np.ndarray, degrees: Sequence[float]) -> dict[float, int]:
    """Sample index where each elevation [deg] is first reached (those reached only)."""
    reached = np.degrees(elevation)
    return {d: int(np.argmax(reached >= d)) for d in degrees if reached.max() >= d}


def simulate(options: ScenarioOptions, model: ShoulderModel | None = None,
             progress: Callable[[str, int, int], None] | None = None) -> dict[str, GHRun]:
    """Run the scenario on options.models; progress(gh, step, steps). With both models and a
    second core, the 3-DOF run goes on in a forked process beside the six-DOF one (the same
    results; it reports no progress: one bar a terminal line)."""
    model = model or load_model()
    motion = scenario_motion(options, Skeleton(model))

    def run(gh: str, report: Callable[[int, int], None] | None = None) -> GHRun:
        mj_model = scenario_model(model, gh == "6dof", options.strings, options.load_kg)
        return run_model(mj_model, model, motion, options, gh, report)

    aside = {}
    if len(options.models) == 2 and spare_core():
        aside["3dof"] = forked(lambda: run("3dof"), "3-DOF run")
    runs = {}
    for gh in options.models:
        report = None if progress is None else (lambda s, n, gh=gh: progress(gh, s, n))
        runs[gh] = aside[gh]() if gh in aside else run(gh, report)
    return runs


@dataclass(frozen=True, eq=False)
class Simulation:
    """The scenario's runs (SPEC §6). runs: gh ("6dof", "3dof") -> `GHRun`; summary: the
    numbers of summary.json (SI units). hht (n, 3) [m]: the six-DOF run's humeral head
    translation in the glenoid frame (inferior→superior, posterior→anterior, lateral→medial),
    origin the reference head centre; time (n,) [s] and joint_force (n, 3) [N] (force on the
    humerus from the scapula, thorax frame) of the first run (the six-DOF one when run).
    `save(directory)` writes what `shoulder-mj simulate` writes."""

    model: ShoulderModel
    options: ScenarioOptions
    runs: dict[str, GHRun]
    summary: dict

    @property
    def hht(self) -> np.ndarray:
        if "6dof" not in self.runs:
            raise InvalidParameterError("no six-DOF run: simulate with gh='6dof' or 'both'")
        return self.runs["6dof"].result.gh_translation

    @property
    def time(self) -> np.ndarray:
        return next(iter(self.runs.values())).result.time

    @property
    def joint_force(self) -> np.ndarray:
        return next(iter(self.runs.values())).joint_force

    def save(self, directory: str | Path, plots: bool = True) -> dict[str, Path]:
        """Storage files, summary.json and (with plots) the figures; docs/contact.md lists
        them."""
        return write_outputs(self.runs, self.summary, directory, self.model, self.options, plots)


def simulate_motion(model: ShoulderModel | Scaling | None = None,
                    motion: str = "scapular-abduction", *, duration: float = 7.2,
                    gh: str = "both", strings: int | None = None,
                    load_kg: float = 0.0, elements: int = SCENARIO_CONTACT.elements,
                    stability_margin: float | None = None,
                    control_period: float = CONTROL_PERIOD,
                    window: tuple[float, float] | None = None,
                    progress: Callable[[str, int, int], None] | None = None) -> Simulation:
    """Muscle-driven forward dynamics of a motion preset with the six-DOF GH joint and
    cartilage contact and/or the ideal ball joint (SPEC §6): duration [s]; gh "6dof", "3dof"
    or "both"; strings per muscle group (None: the data file's); load_kg [kg] in the hand;
    elements of the humeral head surface; stability_margin: keep the predicted joint load in
    the stability cone narrowed to this fraction of the fossa radii (None: no cone);
    control_period [s]: how often the muscle tensions are solved (held in between);
    window (start, end) [s]: only that part of the motion; progress(gh, step, steps)."""
    if strings is not None and not 1 <= strings <= 20:
        raise InvalidParameterError(f"strings {strings}: strings per muscle group must be in "
                                    "1..20")
    if elements < 100:
        raise InvalidParameterError(f"elements {elements}: need at least 100 head elements")
    options = ScenarioOptions(motion=motion, duration=duration, gh=gh, strings=strings,
                              load_kg=load_kg,
                              contact=replace(SCENARIO_CONTACT, elements=elements),
                              stability_margin=stability_margin,
                              control_period=control_period,
                              window=None if window is None else tuple(window))
    model = load_model() if model is None else model_of(model)
    runs = simulate(options, model, progress)
    return Simulation(model, options, runs, summarise(runs, options, model))


def at_elevations(run: GHRun, values: np.ndarray, degrees: Sequence[float]
                  ) -> dict[str, float | None]:
    """values (n,) interpolated at humerothoracic elevations [deg] on the way up (to the
    highest sample; up to REACH_TOLERANCE_DEG short counts as reached, e.g. 150° at the end of
    a 150° preset tracked to 1e-3 rad); None for elevations the motion does not reach."""
    elevation = np.degrees(run.elevation)
    top = int(np.argmax(elevation))
    rising = np.maximum.accumulate(elevation[:top + 1])
    return {f"{d:g}": float(np.interp(d, rising, values[:top + 1]))
            if rising[0] <= d <= rising[-1] + REACH_TOLERANCE_DEG else None for d in degrees}


def summarise(runs: dict[str, GHRun], options: ScenarioOptions, model: ShoulderModel) -> dict:
    """The summary.json content (SI units; elevations in degrees as keys)."""
    body_weight = model.subject["weight_kg"] * GRAVITY
    first = next(iter(runs.values()))  # the six-DOF run when there is one
    summary: dict = {
        "motion": options.motion, "duration_s": options.duration, "models": list(runs),
        "muscles": list(options.muscles), "strings": options.strings, "load_kg": options.load_kg,
        "tracking_rate_per_s": options.tracking_rate,
        "stability_margin": options.stability_margin,
        "control_period_s": options.control_period, "contact": asdict(options.contact),
        "body_weight_n": body_weight,
        "real_time_factor": first.real_time_factor,
        "tracking_error_max_rad": float(np.abs(first.tracking_error).max()),
    }
    for gh, run in runs.items():
        force = np.linalg.norm(run.joint_force, axis=1)
        section = {
            "real_time_factor": run.real_time_factor, "wall_time_s": run.wall_time,
            "tracking_error_max_rad": dict(zip(GH_ROTATIONS,
                                               np.abs(run.tracking_error).max(0).tolist())),
            "orientation_error_max_rad": float(run.orientation_error.max()),
            "joint_force_n": at_elevations(run, force, REPORT_DEG),
            "joint_force_percent_body_weight": {
                k: None if v is None else 100.0 * v / body_weight
                for k, v in at_elevations(run, force, REPORT_DEG).items()},
            "peak_joint_force_n": float(force.max()),
            "peak_at_elevation_deg": float(np.degrees(run.elevation[int(np.argmax(force))])),
            "qp": asdict(run.statistics),
        }
        if gh == "6dof":
            hht = run.result.gh_translation
            section |= {
                "hht_range_m": dict(zip(HHT_AXES, np.ptp(hht, axis=0).tolist())),
                "hht_min_m": dict(zip(HHT_AXES, hht.min(0).tolist())),
                "hht_max_m": dict(zip(HHT_AXES, hht.max(0).tolist())),
                "max_pressure_pa": at_elevations(run, run.result.max_pressure, PRESSURE_DEG),
                "max_strain": at_elevations(run, run.result.max_strain, PRESSURE_DEG),
                "contact_area_m2": at_elevations(run, run.result.contact_area, REPORT_DEG),
                "capsule_force_n": at_elevations(
                    run, np.linalg.norm(run.result.capsule_force, axis=1), REPORT_DEG),
                "peak_capsule_force_n": float(
                    np.linalg.norm(run.result.capsule_force, axis=1).max()),
            }
        summary[gh] = section
    if len(runs) == 2:
        six, three = (summary[g]["joint_force_n"] for g in ("6dof", "3dof"))
        summary["difference_3dof_vs_6dof_percent"] = {
            k: None if six[k] is None else 100.0 * (three[k] - six[k]) / six[k] for k in six}
    return summary


def glenoid_pressure(contact: HumeralHeadContact, translation: np.ndarray,
                     rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Elastic pressure [Pa] per head element in contact and its glenoid-surface position
    (inferior–superior, posterior–anterior) [m], for the pressure maps: the layer law and fossa
    window of `HumeralHeadContact.evaluate` per element (which only returns totals)."""
    surface = contact.surface
    points = contact.head_radius * rotation @ surface.normals \
        + (np.asarray(translation) - contact.glenoid_center)[:, None]
    radius = np.linalg.norm(points, axis=0)
    inside = radius > contact.glenoid_radius
    directions = points[:, inside] / radius[inside]
    pressure = contact.fossa_window(directions)[0] * contact.layer.pressure(
        radius[inside] - contact.glenoid_radius)
    keep = pressure > 0
    return contact.glenoid_radius * directions[:2, keep].T, pressure[keep]


def write_outputs(runs: dict[str, GHRun], summary: dict, out: str | Path,
                  model: ShoulderModel, options: ScenarioOptions, plots: bool = True
                  ) -> dict[str, Path]:
    """Storage files, summary.json and (with plots) the figures into `out` (docs/contact.md
    lists them)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    for gh, run in runs.items():
        suffix = "" if gh == next(iter(runs)) else f"_{gh}"
        time = np.round(run.result.time, 9)[:, None]  # 1 ms steps: no 0.010000000000000002
        if gh == "6dof":
            files["hht"] = _write(out / "hht.sto", "hht", ("time", *HHT_AXES),
                                  np.hstack([time, run.result.gh_translation]), {
                                      "units": "s, m", "frame": "glenoid (inferior-superior, "
                                      "posterior-anterior, lateral-medial), origin the "
                                      "reference head centre"})
            columns = ("time", "force", "force_x", "force_y", "force_z", "area", "max_pressure",
                       "cop_inferior_superior", "cop_posterior_anterior", "cop_lateral_medial",
                       "max_strain", "capsule_force")
            data = np.hstack([time, np.linalg.norm(run.joint_force, axis=1)[:, None],
                              run.joint_force, run.result.contact_area[:, None],
                              run.result.max_pressure[:, None], run.result.center_of_pressure,
                              run.result.max_strain[:, None],
                              np.linalg.norm(run.result.capsule_force, axis=1)[:, None]])
            units = "s, N, N (thorax frame), m2, Pa, m (glenoid frame), 1, N"
        else:
            columns = ("time", "force", "force_x", "force_y", "force_z")
            data = np.hstack([time, np.linalg.norm(run.joint_force, axis=1)[:, None],
                              run.joint_force])
            units = "s, N, N (thorax frame)"
        files[f"contact{suffix}"] = _write(out / f"contact{suffix}.sto", f"contact{suffix}",
                                           columns, data, {
                                               "units": units, "gh_model": gh, "force":
                                               "exerted by the scapula on the humerus"})
        files[f"muscle_forces{suffix}"] = _write(
            out / f"muscle_forces{suffix}.sto", f"muscle_forces{suffix}",
            ("time", *run.string_names), np.hstack([time, run.result.tensions]),
            {"units": "s, N", "gh_model": gh, "controlled": ",".join(options.muscles)})
    files["summary"] = out / "summary.json"
    files["summary"].write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    if plots:
        files.update(plot_outputs(runs, model, out))
    return files


def plot_outputs(runs: dict[str, GHRun], model: ShoulderModel, out: str | Path
                 ) -> dict[str, Path]:
    """The figures into `out`: head translation (six-DOF), joint force, pressure maps
    (six-DOF)."""
    out = Path(out)
    files = {"force_plot": plot_joint_force(runs, model, out / "contact_force.png")}
    if "6dof" in runs:
        files["hht_plot"] = plot_hht(runs, out / "hht.png")
        files["pressure_plot"] = plot_pressure_maps(runs["6dof"], model,
                                                    out / "pressure_map.png")
    return files


def _figure(rows: int, columns: int, size: tuple[float, float]):
    plt = pyplot()

    return plt, *plt.subplots(rows, columns, figsize=size, squeeze=False)


def plot_hht(runs: dict[str, GHRun], path: Path) -> Path:
    """Humeral head translation [mm] per glenoid axis against humerothoracic elevation."""
    plt, fig, axes = _figure(1, 3, (12, 3.6))
    run = runs["6dof"]
    for ax, name, values in zip(axes[0], HHT_AXES, run.result.gh_translation.T):
        ax.plot(np.degrees(run.elevation), values * 1e3, "k", lw=1.2)
        ax.set_title(name.replace("_", "–") + " (+ toward the second)", fontsize=9)
        ax.set_xlabel("humerothoracic elevation [deg]")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("head centre, glenoid frame [mm]")
    return save_figure(fig, path)


def plot_joint_force(runs: dict[str, GHRun], model: ShoulderModel, path: Path) -> Path:
    """GH contact force (six-DOF) and ball-joint force (3-DOF) [N and % body weight]."""
    plt, fig, axes = _figure(1, 1, (6.5, 4.2))
    ax = axes[0, 0]
    labels = {"6dof": "six-DOF contact force", "3dof": "3-DOF joint force"}
    for gh, run in runs.items():
        ax.plot(np.degrees(run.elevation), np.linalg.norm(run.joint_force, axis=1),
                "k" if gh == "6dof" else "C1--", lw=1.4, label=labels[gh])
    ax.set_xlabel("humerothoracic elevation [deg]")
    ax.set_ylabel("force on the humerus [N]")
    weight = model.subject["weight_kg"] * GRAVITY
    right = ax.secondary_yaxis("right", functions=(lambda f: 100 * f / weight,
                                                   lambda p: p * weight / 100))
    right.set_ylabel("% body weight")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def plot_pressure_maps(run: GHRun, model: ShoulderModel, path: Path) -> Path:
    """Elastic contact pressure [MPa] on the glenoid at MAP_DEG elevations, fossa outline."""
    plt, fig, axes = _figure(1, len(MAP_DEG), (3.2 * len(MAP_DEG), 3.6))
    glenoid = model.glenoid
    angle = np.linspace(0.0, 2.0 * np.pi, 200)
    top = max((p.max() for _, p in run.pressure_maps.values()), default=1.0) / 1e6
    image = None
    for ax, degrees in zip(axes[0], MAP_DEG):
        ax.plot(glenoid.radius_posterior_anterior * 1e3 * np.cos(angle),
                glenoid.radius_inferior_superior * 1e3 * np.sin(angle), "k", lw=0.8)
        if degrees in run.pressure_maps:
            points, pressure = run.pressure_maps[degrees]
            image = ax.scatter(points[:, 1] * 1e3, points[:, 0] * 1e3, c=pressure / 1e6, s=4,
                               vmin=0.0, vmax=top, cmap="viridis")
        ax.set_title(f"{degrees:g}°", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("posterior → anterior [mm]")
    axes[0, 0].set_ylabel("inferior → superior [mm]")
    fig.tight_layout(rect=(0.0, 0.0, 0.92, 1.0))
    if image is not None:
        fig.colorbar(image, cax=fig.add_axes((0.93, 0.2, 0.012, 0.6)), label="pressure [MPa]")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _write(path: Path, name: str, columns: Sequence[str], data: np.ndarray,
           metadata: dict[str, str]) -> Path:
    write_storage(path, Storage(tuple(columns), data, False, name, metadata))
    return path
