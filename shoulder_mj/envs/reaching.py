"""A Gymnasium reaching task on the shipped MuJoCo-muscle file (issue 27; needs the `[rl]` extra).

The arm starts near the rest posture (keyframe `rest`, the GH, elbow and forearm angles jittered)
and must bring the wrist (midpoint of the radial and ulnar styloids, landmarks RS and US) to a
target drawn each episode from the wrist positions of random postures inside the joint ranges.

Action: one excitation in [0, 1] per muscle string (MuJoCo `<muscle>` actuators, activation
dynamics 10/40 ms), held for `frame_skip` physics steps of 1 ms.

Observation (float64, in this order): joint angles qpos [rad] and rates qvel [rad/s] of the 11
coordinates (DESIGN.md order), muscle-tendon lengths [m] and velocities [m/s], activations [-]
(each one per string), the wrist position [m, thorax frame] and the target minus the wrist [m].

Reward per step: -|target - wrist| [m] - EFFORT_WEIGHT * mean(excitation²). The episode
terminates when MuJoCo raises a warning (info["mujoco_warning"] names it; none occurred in 10⁵
random steps, tests/test_envs.py); it is truncated after MAX_EPISODE_STEPS by the registration.

    import gymnasium as gym
    import shoulder_mj.envs.reaching  # registers the id
    env = gym.make("ShoulderMJ-Reach-v0")
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from shoulder_mj.model.files import model_files

ENV_ID = "ShoulderMJ-Reach-v0"
MAX_EPISODE_STEPS = 200  # 2 s at the default frame skip
FRAME_SKIP = 10  # [physics steps of 1 ms] per action
EFFORT_WEIGHT = 0.01  # [m] per unit mean squared excitation
ARM_JOINTS = ("gh_plane_of_elevation", "gh_elevation", "gh_axial_rotation", "elbow_flexion",
              "forearm_pronation")
START_JITTER = 0.05  # [rad] uniform on the arm's joints at reset
WRIST_SITES = ("landmark_RS", "landmark_US")
# Box bounds of the observation (generous: far outside what the model reaches)
OBS_BOUNDS = {"qpos": 100.0, "qvel": 1e4, "length": 2.0, "velocity": 100.0, "position": 4.0}


class ReachingEnv(gym.Env):
    """Reach a wrist target with the MuJoCo-muscle model (module docstring: spaces, reward)."""

    metadata = {"render_modes": []}  # scene.xml and mujoco.Renderer draw the model

    def __init__(self, frame_skip: int = FRAME_SKIP, render_mode: str | None = None):
        if render_mode is not None:
            raise ValueError(f"render_mode '{render_mode}': this environment does not render")
        self.model = mujoco.MjModel.from_xml_path(str(model_files()["mjcf_muscles"]))
        self.data = mujoco.MjData(self.model)
        self.frame_skip = int(frame_skip)
        self.render_mode = render_mode
        self._rest = self.model.key("rest").id
        self._arm_qpos = np.array([self.model.joint(n).qposadr[0] for n in ARM_JOINTS])
        self._arm_range = self.model.jnt_range[[self.model.joint(n).id for n in ARM_JOINTS]]
        self._wrist = np.array([self.model.site(n).id for n in WRIST_SITES])
        nu, nq, nv = self.model.nu, self.model.nq, self.model.nv
        self.action_space = spaces.Box(0.0, 1.0, shape=(nu,), dtype=np.float32)
        high = np.concatenate([np.full(nq, OBS_BOUNDS["qpos"]), np.full(nv, OBS_BOUNDS["qvel"]),
                               np.full(nu, OBS_BOUNDS["length"]),
                               np.full(nu, OBS_BOUNDS["velocity"]), np.ones(nu),
                               np.full(6, OBS_BOUNDS["position"])])
        low = -high
        low[nq + nv:nq + nv + nu] = 0.0
        low[nq + nv + 2 * nu:nq + nv + 3 * nu] = 0.0
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self.target = np.zeros(3)

    def wrist_position(self) -> np.ndarray:
        """[m, thorax] midpoint of the styloids."""
        xpos = self.data.site_xpos
        return 0.5 * (xpos[self._wrist[0]] + xpos[self._wrist[1]])

    def _observation(self) -> np.ndarray:
        d = self.data
        wrist = self.wrist_position()
        return np.concatenate([d.qpos, d.qvel, d.actuator_length, d.actuator_velocity, d.act,
                               wrist, self.target - wrist])

    def _random_target(self) -> np.ndarray:
        """The wrist at a posture drawn uniformly in the arm's joint ranges, girdle at rest."""
        d = self.data
        d.qpos[self._arm_qpos] = self.np_random.uniform(*self._arm_range.T)
        mujoco.mj_kinematics(self.model, d)
        return self.wrist_position().copy()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        m, d = self.model, self.data
        mujoco.mj_resetDataKeyframe(m, d, self._rest)
        self.target = self._random_target()
        mujoco.mj_resetDataKeyframe(m, d, self._rest)
        jitter = self.np_random.uniform(-START_JITTER, START_JITTER, len(ARM_JOINTS))
        d.qpos[self._arm_qpos] = np.clip(d.qpos[self._arm_qpos] + jitter, *self._arm_range.T)
        mujoco.mj_forward(m, d)
        return self._observation(), {"distance": float(np.linalg.norm(self.target
                                                                      - self.wrist_position()))}

    def step(self, action):
        excitation = np.clip(np.asarray(action, dtype=float), 0.0, 1.0)
        self.data.ctrl[:] = excitation
        mujoco.mj_step(self.model, self.data, nstep=self.frame_skip)
        warned = np.flatnonzero(self.data.warning.number)  # one array, not 8 struct reads
        distance = float(np.linalg.norm(self.target - self.wrist_position()))
        reward = -distance - EFFORT_WEIGHT * float(np.mean(excitation**2))
        info = {"distance": distance}
        if warned.size:
            info["mujoco_warning"] = mujoco.mjtWarning(warned[0]).name
        return self._observation(), reward, bool(warned.size), False, info


if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point=ReachingEnv, max_episode_steps=MAX_EPISODE_STEPS)
