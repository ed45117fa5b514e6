"""ChunkStepWrapper: the paper's chunk-level MDP (Sec. "Chunk-level MDP Adaptation"); ReplayFailedStarts: a
training option of this project, not from the paper (replaying the start states the policy failed).

One wrapper step executes a c-step action chunk and returns R_τ = Σ r, for any gymnasium env with a 1-D Box
action space. The baseline penalty of Eq. (9) is not applied here: it needs the policy mean μ_θ(s), which only
the algorithm has, and :class:`~pacact_sb3.PACPPO` subtracts it in its rollout, batched across envs.
"""

from __future__ import annotations

import collections
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .networks import check_n_action_steps, renamed_chunk_size


class ChunkStepWrapper(gym.Wrapper):
    """Executes c-step action chunks: action space Box(c·d_a) in env units, reward R_τ = Σ_{i<c} r_{τc+i}.

    A termination or truncation inside a chunk stops it there; ``info["chunk_steps"]`` says how many actions
    ran. The c−1 inner steps are not rendered when the env offers ``unwrapped.render_observations`` (so a
    chunk cut short by termination/truncation returns the images of the last rendered frame; Metal Touch's
    512-step limit is a multiple of c=8, so time-limit truncation falls on a chunk boundary).

    ``info`` of a chunk step: ``chunk_steps``, ``env_reward`` (Σ r), ``forces`` (one ``f_total`` per control
    step), ``max_force``, ``force_torques`` and the last sub-step's keys (``regions_touched``,
    ``n_regions_touched``, ``is_success``, ``reward_terms`` ...).

    :param env: a gymnasium env with a Box action space of d_a dims.
    :param n_action_steps: c, actions executed per decision (LeRobot's name; paper: 8).
    :param chunk_size: deprecated, the old name of ``n_action_steps`` (as in YAML ``env_wrapper`` entries
        written before the rename): a DeprecationWarning, then used as c. ``chunk_size`` is ACT's K elsewhere.
    """

    def __init__(self, env: gym.Env, n_action_steps: int = 8, *, chunk_size: int | None = None) -> None:
        super().__init__(env)
        box = env.action_space
        if not isinstance(box, spaces.Box) or len(box.shape) != 1:
            raise ValueError(f"ChunkStepWrapper needs a 1-D Box action space, got {box}")
        self.n_action_steps = check_n_action_steps(renamed_chunk_size(n_action_steps, chunk_size, "ChunkStepWrapper"))
        self.step_action_dim = box.shape[0]
        self.action_space = spaces.Box(np.tile(box.low, self.n_action_steps), np.tile(box.high, self.n_action_steps),
                                       dtype=box.dtype)

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict]:
        chunk = np.asarray(action, dtype=np.float64)
        size = self.n_action_steps * self.step_action_dim
        if chunk.size != size:
            raise ValueError(f"a chunk action has c·d_a = {self.n_action_steps}·{self.step_action_dim} = {size} "
                             f"values (shape ({size},)), got shape {chunk.shape}")
        chunk = chunk.reshape(self.n_action_steps, self.step_action_dim)
        base = self.env.unwrapped
        skip_render = hasattr(base, "render_observations")
        env_reward, forces, force_torques = 0.0, [], []
        terminated = truncated = False
        info: dict = {}
        try:
            for i, sub_action in enumerate(chunk):
                if skip_render:
                    base.render_observations = i == self.n_action_steps - 1  # only the observation that is read
                obs, reward, terminated, truncated, info = self.env.step(sub_action.astype(self.env.action_space.dtype))
                env_reward += float(reward)  # Eq. (1): R_τ = Σ_{i=0}^{c-1} r_{τc+i}
                if "f_total" in info:
                    forces.append(float(info["f_total"]))
                if "force_torque" in info:
                    force_torques.append(np.asarray(info["force_torque"]))
                if terminated or truncated:
                    break
        finally:
            if skip_render:
                base.render_observations = True
        info = dict(info)
        info.update(chunk_steps=i + 1, env_reward=env_reward, forces=forces, max_force=max(forces) if forces else 0.0)
        if force_torques:
            info["force_torques"] = np.stack(force_torques)
        return obs, env_reward, terminated, truncated, info


class ReplayFailedStarts(gym.Wrapper):
    """Starts a share of the training episodes again from start states the policy failed (not from the paper).

    Every episode is reset with an explicit seed, so that a start state is its seed: an episode that ends
    (terminated or truncated) without ``info["is_success"]`` puts its seed in a buffer, and an unseeded reset
    takes a seed from that buffer with probability ``replay_prob`` (removing it: it returns if it fails again),
    otherwise a fresh one. A reset with a seed (an evaluation's, SB3's first) runs that seed and seeds the draws.
    A prioritised level replay without scores (Jiang et al., 2021): the RL hears more often from the states where
    the deterministic policy fails, which are ~16% of Square's starts (``results/SquareAssembly-v0/c4_4.8e4/``).
    The buffer is not saved with the model: a resumed run starts it empty.

    Put it inside :class:`ChunkStepWrapper` (listed before it in a zoo ``env_wrapper``): it reads each step's
    ``is_success``. ``reset``'s info and the info of an episode's last step say ``replayed_start`` (PACPPO logs
    ``rollout/replayed_share`` and the success of replayed and fresh starts from it).

    :param env: an env whose ``reset(seed=s)`` always gives the same start state.
    :param replay_prob: probability that an unseeded reset replays a failed start (when the buffer has one).
    :param buffer_size: the most recent failed starts kept.
    """

    def __init__(self, env: gym.Env, replay_prob: float = 0.5, buffer_size: int = 256) -> None:
        super().__init__(env)
        if not 0.0 <= replay_prob <= 1.0:
            raise ValueError(f"ReplayFailedStarts replay_prob must be in [0, 1], got {replay_prob}")
        if buffer_size < 1:
            raise ValueError(f"ReplayFailedStarts buffer_size must be >= 1, got {buffer_size}")
        self.replay_prob = replay_prob
        self.failed_seeds: collections.deque[int] = collections.deque(maxlen=buffer_size)
        self._draws = np.random.default_rng()
        self._seed: int | None = None
        self._replayed = False

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        replayed = False
        if seed is not None:
            self._draws = np.random.default_rng(seed)
        elif self.failed_seeds and self._draws.random() < self.replay_prob:
            index = int(self._draws.integers(len(self.failed_seeds)))
            seed = self.failed_seeds[index]
            del self.failed_seeds[index]
            replayed = True
        else:
            seed = int(self._draws.integers(2**31))
        self._seed, self._replayed = seed, replayed
        obs, info = self.env.reset(seed=seed, options=options)
        return obs, {**info, "replayed_start": replayed}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated or truncated:
            if not info.get("is_success", False) and self._seed is not None:
                self.failed_seeds.append(self._seed)  # the deque drops the oldest beyond buffer_size
            self._seed = None  # one entry per episode, even if stepped past its end
            info = {**info, "replayed_start": self._replayed}
        return obs, reward, terminated, truncated, info
