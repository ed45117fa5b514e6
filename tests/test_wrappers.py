"""ChunkStepWrapper: R_τ, early stop, aggregated info, no inner rendering, baseline penalty, bad input."""

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import torch
from gymnasium import spaces
from tiny_act import STATE_ONLY, make_tiny_checkpoint

from pacact_sb3 import ChunkStepWrapper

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
    env = ChunkStepWrapper(CountingEnv(), chunk_size=4)
    assert env.action_space.shape == (8,)
    env.reset(seed=0)
    chunk = np.arange(8, dtype=np.float32) / 10
    obs, reward, terminated, truncated, info = env.step(chunk)
    assert reward == 1 + 2 + 3 + 4 and info["env_reward"] == 10 and info["baseline_penalty"] == 0
    assert info["chunk_steps"] == 4 and obs[0] == 4 and not terminated
    np.testing.assert_allclose(np.stack(env.unwrapped.actions), chunk.reshape(4, 2))
    assert info["forces"] == [1.0, 2.0, 3.0, 4.0] and info["max_force"] == 4.0
    assert info["force_torques"].shape == (4, 6)
    assert env.unwrapped.rendered == [False, False, False, True]  # only the observation that is read
    assert env.unwrapped.render_observations


def test_early_stop_inside_chunk():
    env = ChunkStepWrapper(CountingEnv(end=6), chunk_size=4)
    env.reset(seed=0)
    env.step(np.zeros(8))
    _, reward, terminated, _, info = env.step(np.zeros(8))
    assert terminated and info["chunk_steps"] == 2 and reward == 5 + 6 and len(info["forces"]) == 2
    assert env.unwrapped.render_observations  # restored after an early stop


def test_metal_touch_chunk_info_and_baseline_penalty(state_ckpt):
    env = ChunkStepWrapper(gym.make("MetalTouch-Contour-v0", **STATE_ONLY), chunk_size=8, baseline=str(state_ckpt))
    obs, _ = env.reset(seed=0)
    mu_base = env.baseline_chunk(obs)
    assert mu_base.shape == (48,)
    obs, reward, _, _, info = env.step(mu_base)  # executing the baseline's own chunk: penalty 0
    assert info["baseline_penalty"] == pytest.approx(0.0, abs=1e-10) and reward == pytest.approx(info["env_reward"])
    assert len(info["forces"]) == 8 and {"regions_touched", "n_regions_touched", "is_success"} <= set(info)
    delta = np.full(48, 0.01)
    _, reward, _, _, info = env.step(env.baseline_chunk(obs) + delta)
    assert info["baseline_penalty"] == pytest.approx(2.0 * 48 * 1e-4, rel=1e-3)  # β2·‖a − μ_base‖²
    assert reward == pytest.approx(info["env_reward"] - info["baseline_penalty"])
    env.close()


def test_bad_inputs_are_clear_errors(tmp_path, state_ckpt):
    make = lambda **kw: gym.make("MetalTouch-Contour-v0", **kw)  # noqa: E731
    wide = make_tiny_checkpoint(tmp_path / "wide", **STATE_ONLY, action_dim=7)
    with pytest.raises(ValueError, match="action size is 7"):
        ChunkStepWrapper(make(**STATE_ONLY), 8, baseline=str(wide))
    with pytest.raises(ValueError, match="exceeds the checkpoint's chunk_size=10"):
        ChunkStepWrapper(make(**STATE_ONLY), 12, baseline=str(state_ckpt))
    with pytest.raises(ValueError, match="observation.environment_state"):
        ChunkStepWrapper(make(cameras=()), 8, baseline=str(state_ckpt))
