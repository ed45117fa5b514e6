"""Lead 1 of the convergence diagnosis: what exploration noise does to a pretrained policy (no training).

Rolls the pretrained ACT, wrapped as :class:`~pacact_sb3.ACTActorCriticPolicy` (c-step chunks, the mean of the
Gaussian = the BC chunk), deterministically and with sampled chunks for several log σ, with σ in env units
(rad) or in the checkpoint's normalised action units (``noise_space``). Per setting it prints success, the
return the learner sees (env reward, the training episode limit), its worst episode, how much of it the force
penalty makes, force statistics, and how often a chunk is cut short (termination / time limit inside a chunk).
Beside the deterministic row, each sampled row also counts, on the same reset seeds, the episodes that sampling
wins (success where the mean fails: the outcomes PPO can learn from) and loses (failure where the mean succeeds).
With ``--samples K`` every reset seed is rolled K times per sampled row: the row then also says on how many of the
mean's failures any of the K samples succeeds (the start states that exploration can rescue at all) and the
success rate of the samples there and on the mean's successes; ``--only-mean-failures`` samples only the reset seeds
the mean fails (what exploration finds where the policy fails). ``--dim-log-std D=V`` sets log σ of one action
dimension D (every step of the chunk) to V, e.g. only the gripper's.

Example (README, "Why post-training did not converge")::

    .venv/bin/python benchmarks/noise_scale.py --checkpoint runs/bc/Contour/act --env MetalTouch-Contour-v0 \\
        --episodes 50 --log-std -5.5 -5.0 -6.5 -8.0 --spaces env normalized
    .venv/bin/python benchmarks/noise_scale.py --checkpoint runs/s27/bc_cos_s0 --env SquareAssembly-v0 \\
        --episodes 30 --n-action-steps 8 --log-std -2.5 -2.0 -1.5 --spaces normalized --noise-correlation 0.9 \\
        --env-kwargs '{"reward_mode": "shaped", "max_episode_steps": 256}'   # results/SquareAssembly-v0/noise_probe/
    .venv/bin/python benchmarks/noise_scale.py --checkpoint runs/s29/bc_cos_s0 --env SquareAssembly-v0 \\
        --episodes 30 --n-action-steps 8 --log-std -2.5 --spaces normalized --noise-correlation 0.9 --samples 8 \\
        --env-kwargs '{"reward_mode": "shaped", "max_episode_steps": 256}'   # results/SquareAssembly-v0/rescue/
"""

from __future__ import annotations

import argparse
import json

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import torch

from pacact_sb3 import ACTActorCriticPolicy, ChunkStepWrapper
from pacact_sb3.lerobot_bridge import env_kwargs_from_features, load_act_checkpoint

FORCE_LIMIT = 60.0


def make_policy(checkpoint: str, env: ChunkStepWrapper, log_std: float, space: str,
                correlation: float = 0.0, dim_log_std: dict[int, float] | None = None) -> ACTActorCriticPolicy:
    policy = ACTActorCriticPolicy(env.observation_space, env.action_space, lambda _: 1e-6, pretrained_path=checkpoint,
                                  log_std_init=log_std, noise_space=space, n_action_steps=env.n_action_steps,
                                  noise_correlation=correlation).eval()
    with torch.no_grad():
        per_step = policy.log_std.view(env.n_action_steps, -1)  # the chunk's layout: c rows of d_a
        for dim, value in (dim_log_std or {}).items():
            per_step[:, dim] = value
    return policy


def dim_override(text: str) -> tuple[int, float]:
    """``D=V`` (action dimension D, log σ V) for ``--dim-log-std``."""
    dim, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"expected DIM=LOG_STD (e.g. 6=-0.5), got {text!r}")
    return int(dim), float(value)


def rollout(policy: ACTActorCriticPolicy, env: ChunkStepWrapper, seed: int, deterministic: bool) -> dict:
    """One episode; reward terms summed over every control step (the raw env under the wrapper)."""
    obs, _ = env.reset(seed=seed)
    terms: dict[str, float] = {}
    forces, cut_short, chunks, done, info = [], 0, 0, False, {}
    base = env.env
    while not done:
        chunk, _ = policy.predict(obs, deterministic=deterministic)
        chunk = chunk.reshape(env.n_action_steps, -1)
        chunks += 1
        for i, action in enumerate(chunk):
            obs, reward, terminated, truncated, info = base.step(action.astype(np.float32))
            forces.append(info["f_total"])
            for key, value in info.get("reward_terms", {"reward": reward}).items():  # Square's sparse reward: one term
                terms[key] = terms.get(key, 0.0) + value
            done = terminated or truncated
            if done:
                cut_short += i + 1 < env.n_action_steps
                break
    forces = np.asarray(forces)
    return {"success": bool(info["is_success"]), "return": sum(terms.values()), "terms": terms, "chunks": chunks,
            "cut_short": cut_short, "peak_force": float(forces.max()), "over_limit": float(np.mean(forces > 60.0)),
            "steps": len(forces)}


def mean_failures(seeds: list[int], mean_episodes: list[dict]) -> tuple[list[int], list[dict]]:
    """The reset seeds whose deterministic rollout failed, with those rollouts (``--only-mean-failures``)."""
    failed = [i for i, episode in enumerate(mean_episodes) if not episode["success"]]
    return [seeds[i] for i in failed], [mean_episodes[i] for i in failed]


def summarise(label: str, episodes: list[dict], deterministic: list[dict] | None = None, samples: int = 1) -> dict:
    """One row; ``episodes`` holds ``samples`` consecutive rollouts per reset seed, in the seeds' order."""
    returns = np.array([e["return"] for e in episodes])
    p_force = np.array([e["terms"].get("p_force", 0.0) for e in episodes])
    row = {
        "setting": label,
        "success": float(np.mean([e["success"] for e in episodes])),
        "return_mean": float(returns.mean()), "return_std": float(returns.std()), "return_worst": float(returns.min()),
        "p_force_mean": float(p_force.mean()),
        "return_var_share_p_force": float(np.var(p_force) / max(np.var(returns), 1e-12)),
        "median_peak_force": float(np.median([e["peak_force"] for e in episodes])),
        "readings_over_60N": float(np.mean(np.concatenate([[e["over_limit"]] * e["steps"] for e in episodes]))),
        "episodes_over_60N": float(np.mean([e["peak_force"] > FORCE_LIMIT for e in episodes])),
        "cut_short_per_chunk": float(sum(e["cut_short"] for e in episodes) / sum(e["chunks"] for e in episodes)),
    }
    if deterministic is not None:  # the same reset seeds, in order
        per_seed = np.array([e["success"] for e in episodes], dtype=float).reshape(len(deterministic), samples)
        mean_ok = np.array([d["success"] for d in deterministic])
        row["wins_over_mean"] = int(per_seed[~mean_ok].sum())
        row["losses_to_mean"] = int((1 - per_seed[mean_ok]).sum())
        if samples > 1:
            row["samples_per_seed"] = samples
            row["per_seed_success"] = per_seed.mean(axis=1).tolist()
            row["mean_failures"] = int((~mean_ok).sum())
            row["mean_failures_rescued_by_any"] = int((per_seed[~mean_ok].max(axis=1, initial=0) > 0).sum())
            row["success_on_mean_failures"] = float(per_seed[~mean_ok].mean()) if (~mean_ok).any() else None
            row["success_on_mean_successes"] = float(per_seed[mean_ok].mean()) if mean_ok.any() else None
    print(f"{label:>22} | {row['success']:6.0%} | {row['return_mean']:8.1f} ± {row['return_std']:7.1f} | "
          f"{row['return_worst']:8.1f} | {row['p_force_mean']:8.1f} | {row['return_var_share_p_force']:5.2f} | "
          f"{row['median_peak_force']:7.1f} | {row['readings_over_60N']:6.1%} | {row['episodes_over_60N']:5.0%} | "
          f"{row['cut_short_per_chunk']:.3f}" + (f" | {row['wins_over_mean']:>4} / {row['losses_to_mean']}"
                                                  if "wins_over_mean" in row else ""), flush=True)
    if "mean_failures" in row:
        rate = lambda key: "-" if row[key] is None else f"{row[key]:.0%}"  # noqa: E731
        print(f"{'':>22}   {samples} samples per seed: {row['mean_failures_rescued_by_any']} of the mean's "
              f"{row['mean_failures']} failures rescued by at least one; sample success there "
              f"{rate('success_on_mean_failures')}, on the mean's successes {rate('success_on_mean_successes')}",
              flush=True)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--checkpoint", required=True, help="LeRobot ACT checkpoint folder (the BC policy)")
    parser.add_argument("--env", default="MetalTouch-Contour-v0")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=555, help="reset seeds seed·10⁴ + i (not a test seed)")
    parser.add_argument("--n-action-steps", type=int, default=10)
    parser.add_argument("--log-std", type=float, nargs="+", default=[-5.5, -5.0, -6.5, -8.0])
    parser.add_argument("--spaces", nargs="+", default=["env", "normalized"], choices=["env", "normalized"])
    parser.add_argument("--env-kwargs", type=json.loads, default={},
                        help='JSON over the checkpoint\'s observation kwargs, e.g. \'{"reward_mode": "shaped"}\'')
    parser.add_argument("--noise-correlation", type=float, default=0.0,
                        help="ρ of the sampled chunks' AR(1) noise along the chunk (the cpu zoo file's 0.9)")
    parser.add_argument("--samples", type=int, default=1, help="sampled rollouts per reset seed and setting")
    parser.add_argument("--dim-log-std", type=dim_override, nargs="+", default=[], metavar="DIM=LOG_STD",
                        help="log σ of one action dimension in every chunk step, over --log-std (e.g. 6=-0.5)")
    parser.add_argument("--no-deterministic", action="store_true", help="skip the deterministic row (and wins/losses)")
    parser.add_argument("--only-mean-failures", action="store_true",
                        help="sample only the reset seeds whose deterministic rollout fails: what exploration finds "
                             "on the states the mean cannot solve")
    parser.add_argument("--json", help="also write the rows here")
    args = parser.parse_args()
    if args.only_mean_failures and args.no_deterministic:
        parser.error("--only-mean-failures needs the deterministic rollouts: drop --no-deterministic")
    torch.set_num_threads(1)

    features = load_act_checkpoint(args.checkpoint)[0].config.input_features
    env_kwargs = {**env_kwargs_from_features(features), **args.env_kwargs}
    env = ChunkStepWrapper(gym.make(args.env, **env_kwargs), n_action_steps=args.n_action_steps)
    seeds = [args.seed * 10_000 + i for i in range(args.episodes)]
    scale = make_policy(args.checkpoint, env, -5.5, "normalized").action_scale[: env.step_action_dim]
    print(f"{args.env}, c = {args.n_action_steps}, {args.episodes} episodes "
          f"(limit {env.spec.max_episode_steps or 512}); action std per joint (rad): "
          f"{np.round(scale.numpy(), 4).tolist()}")
    print(f"{'setting':>22} | success | return mean ± std  |   worst  | p_force  | var share | peak F | >60 N  | "
          f"ep>60 | cut short" + ("" if args.no_deterministic else " | wins / losses vs the mean"))
    rows, mean_episodes = [], None
    if not args.no_deterministic:
        policy = make_policy(args.checkpoint, env, -5.5, "env")
        mean_episodes = [rollout(policy, env, s, True) for s in seeds]
        rows.append(summarise("deterministic", mean_episodes))
        if args.only_mean_failures:
            seeds, mean_episodes = mean_failures(seeds, mean_episodes)
            print(f"sampling only the mean's {len(seeds)} failures (reset seeds {seeds})", flush=True)
    overrides = dict(args.dim_log_std)
    suffix = "".join(f", d{dim} {value:+.1f}" for dim, value in overrides.items())
    for space in args.spaces:
        for log_std in args.log_std:
            policy = make_policy(args.checkpoint, env, log_std, space, args.noise_correlation, overrides)
            torch.manual_seed(0)
            episodes = [rollout(policy, env, s, False) for s in seeds for _ in range(args.samples)]
            rows.append(summarise(f"log σ {log_std:+.1f} ({space}{suffix})", episodes, mean_episodes, args.samples))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"env": args.env, "episodes": args.episodes, "n_action_steps": args.n_action_steps,
                       "noise_correlation": args.noise_correlation, "samples": args.samples,
                       "dim_log_std": overrides, "only_mean_failures": args.only_mean_failures,
                       "sampled_seeds": list(seeds),
                       "action_std": scale.tolist(), "rows": rows}, f, indent=2)


if __name__ == "__main__":
    main()
