"""ChunkStepWrapper: the paper's chunk-level MDP (Sec. "Chunk-level MDP Adaptation").

One wrapper step executes a c-step action chunk and returns R_τ = Σ r; optionally it subtracts the
baseline penalty β2·‖a − μ_base(s)‖² of Eq. (9) (r'_t) itself, for any gymnasium env.

**Sampled action vs policy mean.** Algorithm 1 penalises d = ‖μ_θ(s) − μ_base(s)‖² with the policy *mean*.
A standalone wrapper only sees the executed (sampled) chunk a = μ_θ + σ·ε, ε ~ N(0, I), so it uses
‖a − μ_base‖² = d + 2σ·εᵀ(μ_θ − μ_base) + σ²‖ε‖². The middle term has zero mean and the last has mean
c·d_a·σ², so E‖a − μ_base‖² = d + c·d_a·σ²: the same penalty up to a constant offset (for Metal Touch,
c=8, d_a=6, log σ=−5.5: 48·e⁻¹¹ ≈ 8·10⁻⁴ rad², i.e. β2·offset ≈ 1.6·10⁻³ per chunk) plus zero-mean noise
of std 2σ‖μ_θ − μ_base‖. With deterministic actions (σ → 0) the two are identical. Inside
:class:`~pacact_sb3.PACPPO` with ``baseline=None`` here, the penalty is computed exactly as in Algorithm 1,
with the policy mean, batched across envs.
"""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces

from .networks import build_actor, check_act_fits, frozen, load_act


class ChunkStepWrapper(gym.Wrapper):
    """Executes c-step action chunks: action space Box(c·d_a) in env units, reward R_τ = Σ_{i<c} r_{τc+i}.

    A termination or truncation inside a chunk stops it there; ``info["chunk_steps"]`` says how many actions
    ran. The c−1 inner steps are not rendered when the env offers ``unwrapped.render_observations`` (so a
    chunk cut short by termination/truncation returns the images of the last rendered frame; Metal Touch's
    512-step limit is a multiple of c=8, so time-limit truncation falls on a chunk boundary).

    ``info`` of a chunk step: ``chunk_steps``, ``env_reward`` (Σ r), ``baseline_penalty`` (β2·d, 0 without a
    baseline), ``forces`` (one ``f_total`` per control step), ``max_force``, ``force_torques`` and the last
    sub-step's keys (``regions_touched``, ``n_regions_touched``, ``is_success``, ``reward_terms`` ...).

    :param env: a gymnasium env with a Box action space of d_a dims.
    :param chunk_size: c, actions executed per decision (paper: 8).
    :param baseline: ``None`` (no penalty here; PACPPO adds it batched), a LeRobot ACT checkpoint directory,
        a ``(ACTPolicy, preprocessor, postprocessor)`` tuple, or an :class:`~pacact_sb3.networks.ACTChunkActor`.
        Its first c actions are μ_base(s); it is frozen, never trained.
    :param beta2: β2, the baseline-penalty weight (paper: 2.0).
    """

    def __init__(self, env: gym.Env, chunk_size: int = 8, baseline: Any = None, beta2: float = 2.0) -> None:
        super().__init__(env)
        box = env.action_space
        if not isinstance(box, spaces.Box) or len(box.shape) != 1:
            raise ValueError(f"ChunkStepWrapper needs a 1-D Box action space, got {box}")
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int | np.integer) or chunk_size < 1:
            raise ValueError(f"chunk_size must be an integer >= 1, got {chunk_size!r}")
        self.chunk_size = int(chunk_size)
        self.beta2 = float(beta2)
        self.step_action_dim = box.shape[0]
        self.action_space = spaces.Box(np.tile(box.low, self.chunk_size), np.tile(box.high, self.chunk_size),
                                       dtype=box.dtype)
        self.baseline = self._make_baseline(baseline)
        self._last_obs: Any = None

    def _make_baseline(self, baseline: Any):
        from .networks import ACTChunkActor

        if baseline is None:
            return None
        if isinstance(baseline, ACTChunkActor):
            actor = copy.deepcopy(baseline)  # never freeze the caller's (maybe trainable) module
            check_act_fits(actor.config, self.observation_space, self.step_action_dim, self.chunk_size)
            if actor.n_actions != self.chunk_size:
                raise ValueError(f"baseline actor gives {actor.n_actions} actions, the wrapper executes "
                                 f"{self.chunk_size}")
        else:
            loaded = load_act(baseline)
            check_act_fits(loaded[0].config, self.observation_space, self.step_action_dim, self.chunk_size)
            actor = build_actor(loaded, self.chunk_size)[0]
        return frozen(actor)

    @property
    def has_baseline(self) -> bool:
        """Whether this wrapper subtracts the baseline penalty itself (PACPPO then does not)."""
        return self.baseline is not None

    def reset(self, **kwargs) -> tuple[Any, dict]:
        obs, info = self.env.reset(**kwargs)
        self._last_obs = obs
        return obs, info

    def baseline_chunk(self, obs: Any) -> np.ndarray:
        """μ_base(s): the frozen baseline's first c actions, flattened (c·d_a,), env units."""
        with torch.inference_mode():
            return self.baseline.predict(obs)[0].cpu().numpy()

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict]:
        chunk = np.asarray(action, dtype=np.float64)
        size = self.chunk_size * self.step_action_dim
        if chunk.size != size:
            raise ValueError(f"a chunk action has c·d_a = {self.chunk_size}·{self.step_action_dim} = {size} values "
                             f"(shape ({size},)), got shape {chunk.shape}")
        chunk = chunk.reshape(self.chunk_size, self.step_action_dim)
        penalty = 0.0
        if self.baseline is not None:
            # Eq. (9) (r'_t): β2·‖a − μ_base(s)‖², executed chunk vs baseline (see the module docstring)
            penalty = self.beta2 * float(np.sum((chunk.reshape(-1) - self.baseline_chunk(self._last_obs)) ** 2))
        base = self.env.unwrapped
        skip_render = hasattr(base, "render_observations")
        env_reward, forces, force_torques = 0.0, [], []
        terminated = truncated = False
        info: dict = {}
        try:
            for i, sub_action in enumerate(chunk):
                if skip_render:
                    base.render_observations = i == self.chunk_size - 1  # only the observation that is read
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
        info.update(chunk_steps=i + 1, env_reward=env_reward, baseline_penalty=penalty, forces=forces,
                    max_force=max(forces) if forces else 0.0)
        if force_torques:
            info["force_torques"] = np.stack(force_torques)
        self._last_obs = obs
        return obs, env_reward - penalty, terminated, truncated, info
