"""Rollout buffer that remembers how many actions of each chunk ran (as sb3-contrib's maskable buffer remembers
action masks).

A chunk is *cut short* when the episode ends inside it (success, time limit): only its first k < c actions were
executed. With ``PACPPO(cut_short="executed")`` the chunk's log-probability (and so the ratio ρ_τ and the KL
term) covers those k·d_a executed dimensions only, and a time-limit bootstrap uses γ^k instead of Γ = γ^c.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import NamedTuple

import numpy as np
import torch as th
from stable_baselines3.common.buffers import DictRolloutBuffer
from stable_baselines3.common.type_aliases import TensorDict
from stable_baselines3.common.vec_env import VecNormalize


class ChunkRolloutBufferSamples(NamedTuple):
    observations: TensorDict
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor
    chunk_steps: th.Tensor


class ChunkRolloutBuffer(DictRolloutBuffer):
    """:class:`~stable_baselines3.common.buffers.DictRolloutBuffer` + ``chunk_steps`` (actions executed per chunk),
    written by :meth:`~pacact_sb3.pac_ppo.PACPPO.collect_rollouts` at ``pos`` before it adds the transition."""

    def reset(self) -> None:
        self.chunk_steps = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)
        super().reset()

    def get(self, batch_size: int | None = None) -> Generator[ChunkRolloutBufferSamples, None, None]:  # type: ignore[override]
        if not self.generator_ready:
            self.chunk_steps = self.swap_and_flatten(self.chunk_steps)  # before the parent marks itself ready
        yield from super().get(batch_size)

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None) -> ChunkRolloutBufferSamples:  # type: ignore[override]
        samples = super()._get_samples(batch_inds, env)
        return ChunkRolloutBufferSamples(*samples, chunk_steps=self.to_torch(self.chunk_steps[batch_inds].flatten()))
