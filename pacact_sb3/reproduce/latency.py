"""Per-decision latency and peak memory of each deployed policy, on one saved observation (experiment 2)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)

from ..demo import spawn_pool
from ..lerobot_bridge import OBS_ENV_STATE, OBS_IMAGES_PREFIX
from .budgets import CONTOUR

ROWS = ("ACT (LeRobot, + processors)", "Diffusion Policy (LeRobot)", "PAC-ACT actor", "PAC-ACT actor + critic loaded")


def _peak_rss_mb() -> float:
    """This process's peak RSS (``VmHWM``; unlike ``ru_maxrss`` not inherited across fork + exec)."""
    line = next(x for x in Path("/proc/self/status").read_text().splitlines() if x.startswith("VmHWM:"))
    return int(line.split()[1]) / 1024


def _decision(row: str, folder: Path, obs: dict[str, np.ndarray], device: str):
    """Load one row's policy; return (a callable making one decision on ``obs``, its parameter count)."""
    import gymnasium as gym
    import torch

    from ..lerobot_bridge import load_act_checkpoint, observation_to_batch

    if row == ROWS[0]:
        policy, pre, post = load_act_checkpoint(folder / "act", device=device)
        return (lambda: post(policy.predict_action_chunk(pre(observation_to_batch(obs, device))))), _count(policy)
    if row == ROWS[1]:
        from ..evaluation.runners import LeRobotDiffusionRunner

        runner = LeRobotDiffusionRunner(folder / "diffusion", device=device)

        def denoise():
            runner.reset()  # every call a decision: fills the observation history, denoises a chunk
            return runner.act(obs)

        return denoise, _count(runner.policy)
    from ..networks import build_actor

    c = int(load_act_checkpoint(folder / "act")[0].config.n_action_steps)
    tensors = {k: torch.as_tensor(v, device=device)[None] for k, v in obs.items()}
    if row == ROWS[2]:
        actor = build_actor(folder / "act", c)[0].to(device).eval()
        return (lambda: actor(tensors)), _count(actor)
    from ..policies import ACTActorCriticPolicy
    from ..wrappers import ChunkStepWrapper

    env = ChunkStepWrapper(gym.make(CONTOUR, **_env_kwargs(obs)), n_action_steps=c)
    policy = ACTActorCriticPolicy(env.observation_space, env.action_space, lambda _: 1e-6,
                                  pretrained_path=folder / "act", n_action_steps=c).to(device).eval()
    env.close()
    return (lambda: policy.actor(tensors)), _count(policy.actor) + _count(policy.critic)


def _count(module) -> int:
    return sum(p.numel() for p in module.parameters())


def _env_kwargs(obs: dict[str, np.ndarray]) -> dict:
    cameras = tuple(k.removeprefix(OBS_IMAGES_PREFIX) for k in obs if k.startswith(OBS_IMAGES_PREFIX))
    size = obs[OBS_IMAGES_PREFIX + cameras[0]].shape[0] if cameras else 96  # H x W x 3
    return {"cameras": cameras, "image_size": size, "environment_state": OBS_ENV_STATE in obs}


def measure_row(row: str, folder: str, decisions: int, threads: int = 1) -> dict:
    """Latency statistics (after one warm-up decision), peak RSS and CUDA peak of one row."""
    import torch

    from ..metrics import latency_stats

    torch.set_num_threads(threads)
    device = "cuda" if torch.cuda.is_available() else "cpu"
    folder = Path(folder)
    obs = dict(np.load(folder / "observation.npz"))
    decide, parameters = _decision(row, folder, obs, device)
    seconds = []
    with torch.inference_mode():
        for i in range(decisions + 1):
            start = time.perf_counter()
            decide()
            if device == "cuda":
                torch.cuda.synchronize()
            if i:
                seconds.append(time.perf_counter() - start)
    cuda = torch.cuda.max_memory_allocated() / 2**20 if device == "cuda" else None
    return {**latency_stats(seconds), "peak_rss_mb": _peak_rss_mb(), "peak_cuda_mb": cuda, "parameters": parameters,
            "device": device, "threads": threads}


def measure_rows(folder: Path, rows: list[str], image_size: int, decisions: int, fresh_process: bool,
                 progress: bool) -> dict[str, dict]:
    """Save one observation (reset seed 0, the checkpoint's cameras) and measure every row on it."""
    import gymnasium as gym
    from tqdm.auto import tqdm

    from ..evaluation.runners import LeRobotACTRunner

    env = gym.make(CONTOUR, **{**LeRobotACTRunner(folder / "act").env_kwargs(), "image_size": image_size})
    obs, _ = env.reset(seed=0)
    env.close()
    np.savez(folder / "observation.npz", **obs)
    measured = {}
    for row in tqdm(rows, desc="latency", unit="policy", disable=not progress):
        if fresh_process:  # peak memory of this policy alone
            with spawn_pool(1) as pool:
                measured[row] = pool.submit(measure_row, row, str(folder), decisions).result()
        else:
            measured[row] = measure_row(row, str(folder), decisions)
    return measured
