"""Rollout success from a run's tensorboard log and the end-effector path of one validation rollout (experiment 6)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)


def rollout_success(run_dir: Path) -> list[list[float]]:
    """``rollout/success_rate`` (SB3: the last 100 training episodes) against chunk steps; empty before any
    training episode ended."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    points = []
    for tb in sorted((run_dir / "tb").glob("*")):
        events = EventAccumulator(str(tb))
        events.Reload()
        if "rollout/success_rate" in events.Tags()["scalars"]:
            points += [[float(e.step), float(e.value)] for e in events.Scalars("rollout/success_rate")]
    return sorted(points)


def uniform_by_arc_length(points: np.ndarray, n: int) -> np.ndarray:
    """``n`` points along the polyline ``points`` (rows), equally spaced by arc length."""
    lengths = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))]
    if lengths[-1] == 0:
        return np.repeat(points[:1], n, axis=0)
    targets = np.linspace(0.0, lengths[-1], n)
    return np.stack([np.interp(targets, lengths, points[:, k]) for k in range(points.shape[1])], 1)


def validation_trajectory(model_zip: Path, env_id: str, n_points: int, max_steps: int | None = None) -> dict:
    """The probe tip's top-view (x, y) path of the first validation episode (reset seed 1000·10⁴), deterministic,
    ``n_points`` points uniform by arc length; with the part's position, success and steps.

    :param max_steps: episode limit (default: :func:`~pacact_sb3.evaluation.rollout.default_max_steps`)."""
    from ..evaluation.rollout import default_max_steps
    from ..evaluation.runners import SB3Runner
    from ..metrics import VALIDATION_SEED

    runner = SB3Runner(model_zip)
    env = gym.make(env_id, max_episode_steps=max_steps or default_max_steps(env_id), **runner.env_kwargs())
    obs, info = env.reset(seed=VALIDATION_SEED * 10_000)
    runner.reset()
    path = [env.unwrapped.tip_position.copy()]
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(runner.act(obs)[0])
        path.append(env.unwrapped.tip_position.copy())
        done = terminated or truncated
    part = env.unwrapped.part_position.tolist()
    env.close()
    xy = uniform_by_arc_length(np.asarray(path)[:, :2], n_points)
    return {"xy": xy.tolist(), "part_position": part, "success": bool(info["is_success"]), "steps": len(path) - 1}
