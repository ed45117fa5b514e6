"""Lead 2 of the convergence diagnosis: can the critic fit the returns it is given? (the actor frozen)

Collects episodes of the pretrained policy with sampled chunks (as in training: c-step chunks, the training
episode limit), computes each chunk's discounted return-to-go with Γ = γ^c (Monte-Carlo, so the target does not
depend on the critic), then fits a fresh encoder-value critic (``ACTEncoderCritic``, the paper's) on 2/3 of
the episodes for as many Adam steps as a training run gives it, and prints the explained variance on the held-
out third, for several critic learning rates, with and without standardised value targets (running mean / std
of returns, what ``PACPPO(normalize_values=True)`` does).

Example (README, "Why post-training did not converge")::

    .venv/bin/python benchmarks/critic_fit.py --checkpoint runs/bc/Contour/act --env MetalTouch-Contour-v0 \\
        --episodes 60 --log-std -5.0 --steps 1500
"""

from __future__ import annotations

import argparse
import copy
import json

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import torch
from stable_baselines3.common.utils import explained_variance

from pacact_sb3 import ACTActorCriticPolicy, ChunkStepWrapper
from pacact_sb3.lerobot_bridge import env_kwargs_from_features, load_act_checkpoint


def collect(policy: ACTActorCriticPolicy, env: ChunkStepWrapper, seeds: list[int], gamma: float):
    """Per episode: stacked observations and the chunk returns-to-go Σ_k Γ^k R_{τ+k}."""
    episodes = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        observations, rewards, done = [], [], False
        while not done:
            observations.append(obs)
            chunk, _ = policy.predict(obs, deterministic=False)
            obs, reward, terminated, truncated, _ = env.step(chunk)
            rewards.append(reward)
            done = terminated or truncated
        returns = np.zeros(len(rewards))
        running = 0.0
        for i in reversed(range(len(rewards))):
            running = rewards[i] + gamma * running  # Γ = γ^c between chunks (time limit treated as the end)
            returns[i] = running
        stacked = {k: torch.as_tensor(np.stack([o[k] for o in observations])) for k in observations[0]}
        episodes.append((stacked, torch.as_tensor(returns, dtype=torch.float32)))
    return episodes


def concat(episodes):
    keys = episodes[0][0].keys()
    return {k: torch.cat([e[0][k] for e in episodes]) for k in keys}, torch.cat([e[1] for e in episodes])


def fit(critic, train, test, lr: float, steps: int, normalize: bool, batch: int = 32, seed: int = 0) -> dict:
    critic = copy.deepcopy(critic).train()
    optimizer = torch.optim.Adam(critic.parameters(), lr=lr, eps=1e-5)
    (obs, returns), (test_obs, test_returns) = train, test
    mean, std = (returns.mean(), returns.std() + 1e-8) if normalize else (0.0, 1.0)
    generator = torch.Generator().manual_seed(seed)
    for _ in range(steps):
        idx = torch.randint(len(returns), (batch,), generator=generator)
        pred = critic({k: v[idx] for k, v in obs.items()}).flatten()
        loss = torch.nn.functional.mse_loss(pred, (returns[idx] - mean) / std)
        optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(critic.parameters(), 0.5)
        optimizer.step()
    with torch.no_grad():
        pred = critic(test_obs).flatten() * std + mean
        train_pred = critic(obs).flatten() * std + mean
    return {"lr": lr, "normalized": normalize, "steps": steps,
            "ev_heldout": float(explained_variance(pred.numpy(), test_returns.numpy())),
            "ev_train": float(explained_variance(train_pred.numpy(), returns.numpy()))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--checkpoint", required=True)
    parser.add_argument("--env", default="MetalTouch-Contour-v0")
    parser.add_argument("--episodes", type=int, default=60)
    parser.add_argument("--seed", type=int, default=556)
    parser.add_argument("--n-action-steps", type=int, default=10)
    parser.add_argument("--log-std", type=float, default=-5.0)
    parser.add_argument("--noise-space", default="env", choices=["env", "normalized"])
    parser.add_argument("--gamma", type=float, default=0.99, help="step-wise γ (Γ = γ^c)")
    parser.add_argument("--steps", type=int, default=1500, help="Adam steps (a cpu-preset run gives ~1,500)")
    parser.add_argument("--lrs", type=float, nargs="+", default=[1e-5, 2e-5, 1e-4, 1e-3])
    parser.add_argument("--json")
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)

    features = load_act_checkpoint(args.checkpoint)[0].config.input_features
    env = ChunkStepWrapper(gym.make(args.env, **env_kwargs_from_features(features)), n_action_steps=args.n_action_steps)
    policy = ACTActorCriticPolicy(env.observation_space, env.action_space, lambda _: 1e-6,
                                  pretrained_path=args.checkpoint, log_std_init=args.log_std,
                                  noise_space=args.noise_space, n_action_steps=args.n_action_steps).eval()
    episodes = collect(policy, env, [args.seed * 10_000 + i for i in range(args.episodes)],
                       args.gamma**args.n_action_steps)
    split = 2 * len(episodes) // 3
    train, test = concat(episodes[:split]), concat(episodes[split:])
    r = train[1]
    print(f"{args.env}, log σ {args.log_std} ({args.noise_space}), {args.episodes} episodes, {len(r)} + "
          f"{len(test[1])} chunks; return-to-go mean {r.mean():.1f}, std {r.std():.1f}, min {r.min():.1f}, "
          f"max {r.max():.1f}")
    rows = []
    for normalize in (False, True):
        for lr in args.lrs:
            row = fit(policy.critic, train, test, lr, args.steps, normalize)
            rows.append(row)
            print(f"critic lr {lr:.0e}, targets {'standardised' if normalize else 'raw':>12}: explained variance "
                  f"held-out {row['ev_heldout']:+.3f}, train {row['ev_train']:+.3f}", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"env": args.env, "log_std": args.log_std, "noise_space": args.noise_space,
                       "episodes": args.episodes, "rows": rows}, f, indent=2)


if __name__ == "__main__":
    main()
