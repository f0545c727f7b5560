"""Random controls held as a policy with a frame skip sends them (issue 27): uniform in
[0, ctrlrange], a new draw every `hold` seconds, on a shipped MJCF in plain MuJoCo. The run stops
at the first failure: a MuJoCo warning (which one, at which DOF), TS or AI off its ribcage
ellipsoid (|Φ| beyond PHI_BOUND), the GH head beyond its slide limits (six-DOF file) or a stopped
joint beyond STOP_OVERSHOOT past its stop."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

PHI_BOUND = 0.05  # [-] ellipsoid level Φ = Σ (x_i / a_i)² - 1 of TS and AI
STOP_OVERSHOOT = np.radians(15.0)  # [rad] past the elbow's (or forearm's) stop
SLIDE_EXCESS = 0.001  # [m] beyond a GH slide limit (soft limits: 0 cannot hold under load)
STOPPED_JOINTS = ("elbow_flexion", "forearm_pronation")
SLIDES = ("gh_tx", "gh_ty", "gh_tz")
CHECK_EVERY = 10  # [steps] between checks of Φ, the slides and the stops (warnings: every step)


@dataclass(frozen=True)
class HeldRun:
    """The outcome of one run: `failure` is None or what failed first, at `time` [s]; the
    largest |Φ| [-], GH slide excursion beyond its limits [m] and overshoot past a stop [rad]."""

    failure: str | None
    time: float
    max_phi: float
    max_slide_excess: float
    max_stop_overshoot: float


def ellipsoid_levels(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """Φ of landmark_TS and landmark_AI on the geoms thorax_ellipsoid_TS/AI (the exact
    scapulothoracic surfaces, SPEC's ribcage ellipsoids dilated through the rest landmarks)."""
    out = np.empty(2)
    for i, label in enumerate(("TS", "AI")):
        g = m.geom(f"thorax_ellipsoid_{label}").id
        local = d.geom_xmat[g].reshape(3, 3).T @ (d.site_xpos[m.site(f"landmark_{label}").id]
                                                  - d.geom_xpos[g])
        out[i] = np.sum((local / m.geom_size[g]) ** 2) - 1.0
    return out


def held_random_controls(m: mujoco.MjModel, hold: float, seed: int, duration: float,
                         slide_excess: float = SLIDE_EXCESS) -> HeldRun:
    """Run `duration` [s] from keyframe `rest` with controls redrawn every `hold` [s]
    (rng = numpy default_rng(seed)); stop at the first failure (module docstring), the GH head
    failing beyond `slide_excess` [m] past a slide limit."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("rest").id)
    rng = np.random.default_rng(seed)
    low, high = m.actuator_ctrlrange.T
    every = max(1, round(hold / m.opt.timestep))
    names = {m.joint(i).name for i in range(m.njnt)}
    stops = [m.joint(n) for n in STOPPED_JOINTS if n in names]
    stop_qpos = np.array([j.qposadr[0] for j in stops], dtype=int)
    stop_range = np.array([m.jnt_range[j.id] for j in stops]).reshape(-1, 2)
    slides = [m.joint(n) for n in SLIDES if n in names]
    slide_qpos = np.array([j.qposadr[0] for j in slides], dtype=int)
    slide_range = np.array([m.jnt_range[j.id] for j in slides]).reshape(-1, 2)
    max_phi = excess = overshoot = 0.0
    for k in range(round(duration / m.opt.timestep)):
        if k % every == 0:
            d.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(m, d)
        warned = np.flatnonzero(d.warning.number)
        if warned.size:
            i = warned[0]
            what = f"{mujoco.mjtWarning(i).name} (info {d.warning[i].lastinfo})"
            return HeldRun(what, d.time, max_phi, excess, overshoot)
        if k % CHECK_EVERY:
            continue
        max_phi = max(max_phi, float(np.abs(ellipsoid_levels(m, d)).max()))
        q = d.qpos[slide_qpos]
        excess = max(excess, float(np.max(np.concatenate(
            [[0.0], slide_range[:, 0] - q, q - slide_range[:, 1]]))))
        q = d.qpos[stop_qpos]
        overshoot = max(overshoot, float(np.max(np.concatenate(
            [[0.0], stop_range[:, 0] - q, q - stop_range[:, 1]]))))
        failure = (f"|Φ| = {max_phi:.3f}" if max_phi > PHI_BOUND else
                   f"GH head {excess * 1e3:.1f} mm beyond its limits" if excess > slide_excess else
                   f"{np.degrees(overshoot):.1f} deg past a stop" if overshoot > STOP_OVERSHOOT
                   else None)
        if failure is not None or not np.all(np.isfinite(d.qpos)):
            return HeldRun(failure or "non-finite qpos", d.time, max_phi, excess, overshoot)
    return HeldRun(None, d.time, max_phi, excess, overshoot)
