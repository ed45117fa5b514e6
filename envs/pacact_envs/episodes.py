"""The one episode loop of every agent acting in a pacact env: scripted experts (recording, benchmarks) and
evaluated policies (:func:`pacact_sb3.evaluation.rollout.evaluate`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np


def run_episode(
    env: gym.Env,
    reset: Callable[[], None],
    act: Callable[[dict[str, np.ndarray]], np.ndarray],
    seed: int,
    before_step: Callable[[dict[str, np.ndarray], dict[str, Any], np.ndarray], None] | None = None,
    after_step: Callable[[dict[str, Any]], None] | None = None,
) -> tuple[dict[str, Any], int]:
    """Reset ``env`` with ``seed``, then the agent (``reset()``), and step ``act(observation)`` until the episode
    terminates or is truncated.

    :param before_step: called before each step as ``before_step(observation, info, action)``: the observation and
        info the action was chosen from.
    :param after_step: called after each step with its info.
    :return: the last step's info and the number of steps.
    """
    observation, info = env.reset(seed=seed)
    reset()
    steps = 0
    while True:
        action = act(observation)
        if before_step is not None:
            before_step(observation, info, action)
        observation, _, terminated, truncated, info = env.step(action)
        steps += 1
        if after_step is not None:
            after_step(info)
        if terminated or truncated:
            return info, steps
