"""Deterministic evaluation rollouts, one code path for every kind of policy.

A :class:`PolicyRunner` turns raw env observations into one env-unit action per control step and says
whether that call ran the network (a *decision*) so that latency is measured per decision. LeRobot ACT
checkpoints and SB3 PAC-ACT models each have a runner (:mod:`pacact_sb3.evaluation.runners`).
"""

from __future__ import annotations

import resource
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import gymnasium as gym
import numpy as np
import torch
from pacact_envs import check_env_id
from pacact_envs.episodes import run_episode
from pacact_envs.info import ENV_FAMILIES
from tqdm import tqdm

from ..lerobot_bridge import ACTION, OBS_STATE
from ..metrics import EpisodeRecord, force_safety_stats, latency_stats, task_metrics


def default_max_steps(env_id: str) -> int:
    """Evaluation limit of ``env_id``: its env family's (Metal Touch: the paper's 600, longer than its 512-step
    training episodes; SquareAssembly-v0: 500, robomimic's horizon), else the registered ``max_episode_steps``.

    :raises ValueError: for an env with neither.
    """
    if env_id in ENV_FAMILIES:
        return ENV_FAMILIES[env_id].eval_max_steps
    if gym.spec(env_id).max_episode_steps is None:
        raise ValueError(f"{env_id} has no registered max_episode_steps: give the evaluation limit (max_steps)")
    return gym.spec(env_id).max_episode_steps


class PolicyRunner(Protocol):
    name: str

    def env_kwargs(self) -> dict:
        """Env constructor arguments the policy was trained with (cameras, image size, ...)."""

    def features(self) -> tuple[dict, dict]:
        """``(inputs the policy reads, outputs)``: LeRobot ``PolicyFeature`` s by key."""

    def check_env(self, env: gym.Env) -> None:
        """Raise ValueError naming the mismatch if the policy does not fit the env."""

    def reset(self) -> None: ...

    def act(self, observation: dict[str, np.ndarray]) -> tuple[np.ndarray, bool]:
        """Return (action for this control step, whether a network forward pass ran)."""


@dataclass
class EvaluationResult:
    policy: str
    env_id: str
    episodes: list[EpisodeRecord]
    decision_seconds: list[float] = field(repr=False)
    peak_rss_mb: float
    peak_cuda_mb: float | None
    max_steps: int

    def to_dict(self) -> dict:
        """Everything, JSON-ready (per-step forces included), for :meth:`from_dict`."""
        return {
            "policy": self.policy, "env_id": self.env_id, "max_steps": self.max_steps,
            "peak_rss_mb": self.peak_rss_mb, "peak_cuda_mb": self.peak_cuda_mb,
            "decision_seconds": list(self.decision_seconds),
            "episodes": [{"seed": e.seed, "success": e.success, "steps": e.steps, "regions": e.regions_touched,
                          "forces": e.forces.tolist(), "control_dt": e.control_dt} for e in self.episodes],
        }

    @classmethod
    def from_dict(cls, data: dict) -> EvaluationResult:
        episodes = [EpisodeRecord(seed=e["seed"], success=e["success"], steps=e["steps"], regions_touched=e["regions"],
                                  forces=np.asarray(e["forces"], dtype=np.float32), control_dt=e["control_dt"])
                    for e in data["episodes"]]
        return cls(policy=data["policy"], env_id=data["env_id"], episodes=episodes,
                   decision_seconds=data["decision_seconds"], peak_rss_mb=data["peak_rss_mb"],
                   peak_cuda_mb=data["peak_cuda_mb"], max_steps=data["max_steps"])

    def summary(self) -> dict:
        """All paper metrics as one flat dict (JSON-ready)."""
        return {
            "policy": self.policy,
            "env_id": self.env_id,
            **task_metrics(self.episodes, self.max_steps),
            **force_safety_stats([e.forces for e in self.episodes], [e.success for e in self.episodes]),
            **latency_stats(self.decision_seconds),
            "peak_rss_mb": self.peak_rss_mb,
            "peak_cuda_mb": self.peak_cuda_mb,
        }


def episode_seeds(seeds: list[int], episodes: int) -> list[int]:
    """Reset seeds for ``episodes`` episodes per evaluation seed; identical for every method."""
    return [seed * 10_000 + i for seed in seeds for i in range(episodes)]


def evaluate(
    runner: PolicyRunner,
    env_id: str,
    seeds: list[int],
    episodes: int,
    max_steps: int | None = None,
    env_kwargs: dict | None = None,
    video_dir: str | Path | None = None,
    video_episodes: int = 0,
    progress: bool = True,
) -> EvaluationResult:
    """Roll out ``runner`` deterministically on ``episodes`` episodes for each seed in ``seeds``.

    :param max_steps: step limit of an episode (default: :func:`default_max_steps`); it replaces a
        ``max_episode_steps`` in ``env_kwargs`` (a training horizon, as the Square zoo section sets).
    :param video_dir: where to write MP4s of the first ``video_episodes`` episodes (front camera).
    """
    check_env_id(env_id)
    if episodes < 1 or not seeds:
        raise ValueError(f"evaluation needs episodes >= 1 and at least one seed, got {episodes} and {seeds}")
    max_steps = default_max_steps(env_id) if max_steps is None else int(max_steps)
    kwargs = {**runner.env_kwargs(), **(env_kwargs or {})}
    kwargs.pop("max_episode_steps", None)  # a training horizon (zoo env_kwargs): evaluation's limit is max_steps
    if video_episodes:
        kwargs["render_mode"] = "rgb_array"
    try:
        env = gym.make(env_id, max_episode_steps=max_steps, **kwargs)
    except (ValueError, TypeError) as err:  # e.g. the policy's cameras are not this env's
        raise ValueError(_another_env(runner, env_id) or str(err)) from err
    runner.check_env(env)
    records, decision_seconds = [], []
    try:
        bar = tqdm(episode_seeds(seeds, episodes), desc=f"eval {runner.name}", disable=not progress, unit="ep")
        for index, seed in enumerate(bar):
            frames = [] if index < video_episodes else None
            record, seconds = _run_episode(env, runner, seed, frames)
            records.append(record)
            decision_seconds += seconds
            if frames:
                video = Path(video_dir or ".") / f"{runner.name}_seed{seed}.mp4"
                write_video(frames, video, env.metadata["render_fps"])
            bar.set_postfix(success=f"{np.mean([r.success for r in records]):.0%}")
    finally:
        env.close()
    return EvaluationResult(
        policy=runner.name,
        env_id=env_id,
        episodes=records,
        decision_seconds=decision_seconds,
        peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        peak_cuda_mb=_peak_cuda_mb(),
        max_steps=max_steps,
    )


def _another_env(runner: PolicyRunner, env_id: str) -> str | None:
    """The message for a policy trained on another env (its action or state size is not ``env_id``'s), else
    None. Compared on ``env_id`` made without cameras, since the policy's cameras may not exist there."""
    inputs, outputs = runner.features()
    try:
        probe = gym.make(env_id, cameras=())
    except Exception:  # an env without a cameras argument: nothing to compare with
        return None
    try:
        env_action, env_state = tuple(probe.action_space.shape), tuple(probe.observation_space[OBS_STATE].shape)
    finally:
        probe.close()
    action, state = tuple(outputs[ACTION].shape), tuple(inputs[OBS_STATE].shape) if OBS_STATE in inputs else None
    if action == env_action and state in (None, env_state):
        return None
    return (f"this policy was trained for another env: it outputs actions of size {action[0]} and reads "
            f"{sorted(inputs)} ({OBS_STATE} {state}), but {env_id} takes actions of size {env_action[0]} "
            f"({OBS_STATE} {env_state})")


def _run_episode(env: gym.Env, runner: PolicyRunner, seed: int, frames: list | None):
    forces, seconds = [], []

    def act(obs: dict[str, np.ndarray]) -> np.ndarray:
        start = time.perf_counter()
        action, decided = runner.act(obs)
        if decided:
            seconds.append(time.perf_counter() - start)
        return action

    def keep(info: dict) -> None:
        forces.append(info["f_total"])
        if frames is not None:
            frames.append(env.render())

    # a sampling policy's noise (Diffusion Policy draws it from torch's global generator) is the episode's, so an
    # evaluation repeats exactly however its episodes are ordered or split between workers; fork_rng leaves the
    # caller's stream (a training run's exploration noise, between validations) as it was
    with torch.random.fork_rng():  # CPU and CUDA generators
        torch.manual_seed(seed)
        info, steps = run_episode(env, runner.reset, act, seed, after_step=keep)
    episode = EpisodeRecord(
        seed=seed,
        success=bool(info["is_success"]),
        steps=steps,
        regions_touched=int(info["n_regions_touched"]),
        forces=np.asarray(forces, dtype=np.float32),
        control_dt=env.unwrapped.control_dt,
    )
    return episode, seconds


def write_video(frames: list[np.ndarray], path: Path, fps: int) -> Path:
    """Encode RGB frames as an H.264 MP4 with PyAV (LeRobot's video dependency)."""
    import av

    path.parent.mkdir(parents=True, exist_ok=True)
    height, width = frames[0].shape[:2]
    with av.open(str(path), mode="w") as container:
        stream = container.add_stream("libx264", rate=fps)
        stream.width, stream.height, stream.pix_fmt = width - width % 2, height - height % 2, "yuv420p"
        for frame in frames:
            image = av.VideoFrame.from_ndarray(frame[: stream.height, : stream.width], format="rgb24")
            container.mux(stream.encode(image))
        container.mux(stream.encode())
    return path


def _peak_cuda_mb() -> float | None:
    import torch

    return torch.cuda.max_memory_allocated() / 2**20 if torch.cuda.is_available() else None
