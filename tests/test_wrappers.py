"""ChunkStepWrapper: R_τ, early stop, aggregated info, no inner rendering (the chunk MDP; Eq. (9)'s baseline
penalty is PACPPO's, tests/test_pac_ppo.py). ReplayFailedStarts: which start states come back."""

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import torch
from gymnasium import spaces
from tiny_act import STATE_ONLY

from pacact_sb3 import ChunkStepWrapper, ReplayFailedStarts

# One thread: on a shared 2-core machine, 2 OpenMP threads competing with other jobs ran ~30x slower.
torch.set_num_threads(1)


class CountingEnv(gym.Env):
    """Reward = step index; terminates at step ``end``; records the render flag seen at every step."""

    def __init__(self, end: int = 100) -> None:
        self.observation_space = spaces.Box(-np.inf, np.inf, (1,), np.float32)
        self.action_space = spaces.Box(-1, 1, (2,), np.float32)
        self.end, self.render_observations, self.rendered = end, True, []

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t, self.actions = 0, []
        return np.zeros(1, np.float32), {}

    def step(self, action):
        self.t += 1
        self.actions.append(np.asarray(action).copy())
        self.rendered.append(self.render_observations)
        info = {"f_total": float(self.t), "force_torque": np.full(6, self.t, np.float32), "is_success": False}
        return np.array([self.t], np.float32), float(self.t), self.t >= self.end, False, info


def test_reward_sum_and_actions_in_order():
    env = ChunkStepWrapper(CountingEnv(), n_action_steps=4)
    assert env.action_space.shape == (8,)
    env.reset(seed=0)
    chunk = np.arange(8, dtype=np.float32) / 10
    obs, reward, terminated, truncated, info = env.step(chunk)
    assert reward == 1 + 2 + 3 + 4 and info["env_reward"] == 10 and "baseline_penalty" not in info
    assert info["chunk_steps"] == 4 and obs[0] == 4 and not terminated
    np.testing.assert_allclose(np.stack(env.unwrapped.actions), chunk.reshape(4, 2))
    assert info["forces"] == [1.0, 2.0, 3.0, 4.0] and info["max_force"] == 4.0
    assert info["force_torques"].shape == (4, 6)
    assert env.unwrapped.rendered == [False, False, False, True]  # only the observation that is read
    assert env.unwrapped.render_observations


def test_early_stop_inside_chunk():
    env = ChunkStepWrapper(CountingEnv(end=6), n_action_steps=4)
    env.reset(seed=0)
    env.step(np.zeros(8))
    _, reward, terminated, _, info = env.step(np.zeros(8))
    assert terminated and info["chunk_steps"] == 2 and reward == 5 + 6 and len(info["forces"]) == 2
    assert env.unwrapped.render_observations  # restored after an early stop


def test_metal_touch_chunk_info():
    env = ChunkStepWrapper(gym.make("MetalTouch-Contour-v0", **STATE_ONLY), n_action_steps=8)
    obs, _ = env.reset(seed=0)
    _, reward, _, _, info = env.step(np.tile(obs["observation.state"], 8))  # hold the start pose
    assert reward == info["env_reward"] and info["chunk_steps"] == 8
    assert len(info["forces"]) == 8 and {"regions_touched", "n_regions_touched", "is_success"} <= set(info)
    env.close()


def test_old_chunk_size_keyword_is_c_with_a_deprecation_warning():
    with pytest.warns(DeprecationWarning, match="n_action_steps"):
        env = ChunkStepWrapper(CountingEnv(), chunk_size=3)
    assert env.n_action_steps == 3 and env.action_space.shape == (6,)


def _first_obs_equal(a: dict, b: dict) -> bool:
    return all(np.array_equal(a[k], b[k]) for k in a)


def test_replay_failed_starts_restarts_a_failed_square_start_once():
    square = dict(cameras=(), environment_state=True, max_episode_steps=3)
    env = ReplayFailedStarts(gym.make("SquareAssembly-v0", **square), replay_prob=1.0)
    plain = gym.make("SquareAssembly-v0", **square)
    first, info = env.reset(seed=7)
    assert not info["replayed_start"] and _first_obs_equal(first, plain.reset(seed=7)[0])  # a given seed runs as is
    for _ in range(3):
        *_, truncated, info = env.step(np.zeros(7))
    assert truncated and not info["is_success"] and info["replayed_start"] is False and list(env.failed_seeds) == [7]
    replay, info = env.reset()  # the buffer holds the failed start: replay_prob 1 takes it
    assert info["replayed_start"] and _first_obs_equal(replay, first) and list(env.failed_seeds) == []
    fresh, info = env.reset()  # taken out when replayed: a fresh start
    assert not info["replayed_start"] and not _first_obs_equal(fresh, first)
    env.close(), plain.close()


class SucceedingEnv(CountingEnv):
    """CountingEnv whose episodes succeed when ``succeed`` is set."""

    succeed = False

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        return obs, reward, terminated, truncated, {**info, "is_success": self.succeed and terminated}


def test_replay_failed_starts_keeps_only_failures_and_the_newest():
    env = ReplayFailedStarts(SucceedingEnv(end=1), replay_prob=0.0, buffer_size=2)
    env.reset(seed=0)
    for succeed in (False, True, False, False):
        env.unwrapped.succeed = succeed
        env.step(np.zeros(2))
        env.step(np.zeros(2))  # past the end: still one entry per episode
        env.reset()
    assert len(env.failed_seeds) == 2 and env.failed_seeds[0] != 0  # the first failure was pushed out
    with pytest.raises(ValueError, match="replay_prob"):
        ReplayFailedStarts(CountingEnv(), replay_prob=1.5)
