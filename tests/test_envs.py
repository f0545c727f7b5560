"""The Gymnasium reaching environment on the MuJoCo-muscle file (issue 27): Gymnasium's own
checker, the vector API, and random excitations without a MuJoCo warning. Needs gymnasium (in
the `[test]` and `[rl]` extras)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="gymnasium not installed (pip install -e '.[rl]')")
from gymnasium.utils.env_checker import check_env  # noqa: E402

from shoulder_mj.envs import reaching  # noqa: E402

RANDOM_PHYSICS_STEPS = 100_000  # 10⁴ actions at the default frame skip of 10 (benchmark: 10⁵)


def test_registered_env_passes_gymnasiums_checker():
    env = gym.make(reaching.ENV_ID)
    assert env.spec.max_episode_steps == reaching.MAX_EPISODE_STEPS
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checker's warnings fail the test
        check_env(env.unwrapped)
    nu = env.unwrapped.model.nu
    assert env.action_space.shape == (nu,)
    assert env.observation_space.shape == (11 + 11 + 3 * nu + 6,)


def test_observation_layout_and_reward():
    env = reaching.ReachingEnv()
    obs, info = env.reset(seed=3)
    m, d, nu = env.model, env.data, env.model.nu
    np.testing.assert_array_equal(obs[:11], d.qpos)
    np.testing.assert_array_equal(obs[22:22 + nu], d.actuator_length)
    np.testing.assert_array_equal(obs[22 + 2 * nu:22 + 3 * nu], d.act)
    assert np.isclose(np.linalg.norm(obs[-3:]), info["distance"])
    action = np.full(nu, 0.5, dtype=np.float32)
    obs, reward, terminated, truncated, info = env.step(action)
    assert not terminated and not truncated
    assert np.isclose(reward, -info["distance"] - reaching.EFFORT_WEIGHT * 0.25)
    assert np.all(d.act > 0) and d.time == pytest.approx(10 * m.opt.timestep)
    # the target is a wrist position the arm can take: inside its reach from the shoulder
    gh = d.site_xpos[m.site("landmark_GH").id]
    assert 0.1 < np.linalg.norm(env.target - gh) < 0.62


def test_vector_env_steps():
    envs = gym.vector.SyncVectorEnv([lambda: gym.make(reaching.ENV_ID) for _ in range(2)])
    obs, _ = envs.reset(seed=[0, 1])
    assert obs.shape == (2, envs.single_observation_space.shape[0])
    assert not np.allclose(obs[0, -3:], obs[1, -3:])  # different targets
    for _ in range(5):
        obs, reward, terminated, truncated, _ = envs.step(envs.action_space.sample())
    assert np.all(np.isfinite(obs)) and reward.shape == (2,) and not terminated.any()
    envs.close()


def test_random_excitations_raise_no_warning():
    env = gym.make(reaching.ENV_ID)
    env.action_space.seed(0)
    env.reset(seed=0)
    for _ in range(RANDOM_PHYSICS_STEPS // reaching.FRAME_SKIP):
        obs, _, terminated, truncated, info = env.step(env.action_space.sample())
        assert "mujoco_warning" not in info, info
        assert env.observation_space.contains(obs)
        if truncated:
            env.reset()
