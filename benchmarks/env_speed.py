"""Physics steps per second through the Gymnasium reaching environment (issue 27), beside plain
mj_step on the same file in the same run (the machine is shared: the ratio is the figure that
travels), and MuJoCo warnings over 10⁵ random actions. One core:

    OPENBLAS_NUM_THREADS=1 taskset -c 0 python benchmarks/env_speed.py [--actions 100000]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import mujoco
import numpy as np

from shoulder_mj.envs import reaching


def plain_steps_per_second(env: reaching.ReachingEnv, steps: int) -> float:
    """mj_step with a new uniform excitation every frame_skip steps, no observation."""
    m, d = env.model, env.data
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(steps // env.frame_skip):
        d.ctrl[:] = rng.uniform(0.0, 1.0, m.nu)
        mujoco.mj_step(m, d, nstep=env.frame_skip)
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--actions", type=int, default=100_000)
    args = parser.parse_args()
    env = gym.make(reaching.ENV_ID)
    env.action_space.seed(0)
    env.reset(seed=0)
    raw = env.unwrapped
    plain = plain_steps_per_second(raw, 20_000)
    env.reset(seed=0)
    warnings, episodes = {}, 0
    # drawn beforehand: Box.sample's own cost is the caller's, not the environment's
    actions = np.random.default_rng(1).uniform(0.0, 1.0, (args.actions, raw.model.nu))
    actions = actions.astype(np.float32)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, info = env.step(action)
        if "mujoco_warning" in info:
            warnings[info["mujoco_warning"]] = warnings.get(info["mujoco_warning"], 0) + 1
        if terminated or truncated:
            episodes += 1
            env.reset()
    wall = time.perf_counter() - start
    physics = args.actions * raw.frame_skip
    plain_after = plain_steps_per_second(raw, 20_000)
    print(f"{reaching.ENV_ID}: {args.actions} random actions x frame skip {raw.frame_skip} = "
          f"{physics} physics steps in {wall:.1f} s, {episodes} episodes")
    print(f"through the env: {physics / wall:.0f} physics steps/s "
          f"({args.actions / wall:.0f} actions/s)")
    print(f"plain mj_step, same file, before / after: {plain:.0f} / {plain_after:.0f} steps/s "
          f"(env / plain = {physics / wall / (0.5 * (plain + plain_after)):.2f})")
    print(f"MuJoCo warnings: {warnings or 'none'}")


if __name__ == "__main__":
    main()
