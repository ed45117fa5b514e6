"""How much of one PPO update's policy gradient is signal: the cosine between the actor gradients of independent
rollouts of a PAC-ACT model (no training).

The model (its actor, critic and value normalisation, as saved) collects ``--rollouts`` R independent rollouts of
``n_envs × n_steps`` chunks with its own ``collect_rollouts`` (the zoo section's envs, wrapper and baseline
penalty). For each rollout it computes the gradient of the clipped surrogate at θ_old (ratio 1, so the clip is
inactive): ``−mean(Â ∇ log π)`` with the advantages normalised as PPO does, over the ACT parameters that give the
mean (log σ, one number per action dimension, is left out). Two gradients of independent rollouts share the true
gradient g and differ by noise; with n chunks per estimate, E[cos] ≈ 1 / (1 + k/n), k = tr Σ / |g|² (the noise of
one chunk against the signal). The script prints the mean pairwise cosine of single rollouts (n chunks) and of the
means of disjoint groups of m = 2, 4, ... rollouts (m·n chunks: what an update buffer m times larger would see),
and the cosine the 1 / (1 + k/n) law predicts for the groups from the singles' k.

Example (README, "Square Assembly"; seed 22's model at 1.2·10⁴ chunks, the cpu preset's 4 envs × 64 chunks)::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/gradient_agreement.py \\
        runs/s30/logs/pac_ppo/SquareAssembly-v0_s22/final_model.zip --env SquareAssembly-v0 --rollouts 8
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import torch
from stable_baselines3.common.env_util import make_vec_env

from pacact_sb3 import PACPPO
from pacact_sb3.zoo import build_run, parse_overrides


def rollout_gradient(model: PACPPO) -> np.ndarray:
    """The surrogate's gradient at θ_old over the ACT parameters (the mean), for the rollout in the model's buffer."""
    policy = model.policy
    params = [p for p in policy.actor.parameters() if p.requires_grad]
    policy.set_training_mode(True)
    policy.optimizer.zero_grad()
    buffer = model.rollout_buffer
    n = buffer.buffer_size * buffer.n_envs
    mean, std = float(buffer.advantages.mean()), float(buffer.advantages.std(ddof=1))  # PPO's normalisation,
    for data in buffer.get(model.batch_size):                                         # over the whole rollout
        chunk_steps = data.chunk_steps if model.cut_short == "executed" else None
        _, log_prob, _ = policy.evaluate_actions(data.observations, data.actions, chunk_steps)
        advantages = (data.advantages - mean) / (std + 1e-8)
        (-(advantages * log_prob).sum() / n).backward()  # Eq. (6) at ratio 1: −mean(Â ∇ log π)
    grad = torch.cat([p.grad.flatten() for p in params]).detach().cpu().numpy().astype(np.float64)
    policy.optimizer.zero_grad()
    return grad


def mean_cosine(grads: list[np.ndarray]) -> float:
    cos = [a @ b / (np.linalg.norm(a) * np.linalg.norm(b)) for a, b in itertools.combinations(grads, 2)]
    return float(np.mean(cos))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model", help="a PAC-ACT zip (pacact train's final_model.zip or a checkpoint)")
    parser.add_argument("--env", required=True)
    parser.add_argument("--config", default="zoo_configs/pac_ppo_cpu.yml", help="zoo file of the env section")
    parser.add_argument("-params", "--params", nargs="*", default=[], help="zoo overrides, e.g. n_envs:16")
    parser.add_argument("--rollouts", type=int, default=8, help="independent rollouts R")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.rollouts < 2:
        parser.error("--rollouts must be at least 2 (two independent estimates to compare)")
    torch.set_num_threads(1)

    run = build_run(args.config, args.env, parse_overrides(args.params), algo_cls=PACPPO)
    env = make_vec_env(args.env, n_envs=run.n_envs, seed=args.seed, env_kwargs=run.env_kwargs,
                       wrapper_class=run.env_wrapper)
    model = PACPPO.load(args.model, env=env, device="cpu", n_steps=run.algo_kwargs["n_steps"],
                        batch_size=run.algo_kwargs["batch_size"])
    model.tensorboard_log = None  # write nothing into the run's folder
    _, callback = model._setup_learn(args.rollouts * model.n_steps * run.n_envs, None)
    callback.on_training_start(locals(), globals())
    n = model.n_steps * run.n_envs
    n_params = sum(p.numel() for p in model.policy.actor.parameters() if p.requires_grad)
    print(f"{args.model}: {run.n_envs} envs x {model.n_steps} chunks = {n} chunks per rollout, "
          f"{n_params} ACT parameters")
    grads, start = [], time.time()
    for r in range(args.rollouts):
        model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=model.n_steps)
        grads.append(rollout_gradient(model))
        print(f"rollout {r + 1}/{args.rollouts}: |g| {np.linalg.norm(grads[-1]):.4g}, "
              f"return per chunk {model.rollout_buffer.rewards.mean():.3f}, {time.time() - start:.0f} s", flush=True)

    single = mean_cosine(grads)
    k = n * (1 / single - 1) if single > 0 else float("inf")  # E[cos] = 1 / (1 + k/n)
    print(f"mean pairwise cosine, single rollouts ({n} chunks, {len(grads)} estimates): {single:.3f} "
          f"(k = noise / signal per chunk = {k:.0f} chunks)")
    m = 2
    while m <= args.rollouts // 2:
        pooled = [np.mean(grads[i:i + m], axis=0) for i in range(0, len(grads) - m + 1, m)]
        print(f"mean pairwise cosine, groups of {m} ({m * n} chunks, {len(pooled)} estimates): "
              f"{mean_cosine(pooled):.3f} (1 / (1 + k/n) predicts {1 / (1 + k / (m * n)):.3f})")
        m *= 2


if __name__ == "__main__":
    main()
