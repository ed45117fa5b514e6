"""What ``pacact eval --bf16`` changes on a trained model: the chunk error and the episodes' outcome.

Rolls the float32 actor of a PAC-ACT zip out on deterministic episodes; at every decision the deployed actor
(:class:`~pacact_sb3.deploy.DeployedActor`) predicts the chunk on the same observation in float32 and in bfloat16,
and the largest |Δ| in env units is recorded. Then the bf16 actor is evaluated on the same episodes by itself (its own
trajectories), so the success of both can be compared. Prints the figures; ``--out`` writes them as JSON::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bf16_error.py --env MetalTouch-Contour-v0 \\
        --model runs/ab/F24/pac_ppo/MetalTouch-Contour-v0_s22/final_model.zip --episodes 20 --seed 1000 \\
        --out results/speed/bf16_error_contour.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import torch

from pacact_sb3.deploy import DeployedActor
from pacact_sb3.evaluation.rollout import episode_seeds, evaluate
from pacact_sb3.evaluation.runners import SB3Runner


def chunk_errors(runner: SB3Runner, env_id: str, seeds: list[int], max_steps: int) -> list[float]:
    """Largest |bf16 − float32| chunk entry (env units) per decision, along the float32 policy's episodes."""
    actor = runner.model.policy.actor
    full, low = DeployedActor(actor).eval(), DeployedActor(actor, bf16=True).eval()
    env = gym.make(env_id, max_episode_steps=max_steps, **runner.env_kwargs())
    errors = []
    try:
        for seed in seeds:
            obs, _ = env.reset(seed=seed)
            runner.reset()
            for _ in range(max_steps):
                action, decided = runner.act(obs)
                if decided:
                    inputs = [torch.as_tensor(obs[key])[None] for key in full.keys]
                    with torch.inference_mode():
                        errors.append(float((low(*inputs) - full(*inputs)).abs().max()))
                obs, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    break
    finally:
        env.close()
    return errors


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", required=True, help="a PAC-ACT .zip")
    parser.add_argument("--env", required=True)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1000, help="evaluation seed (1000: validation episodes)")
    parser.add_argument("--max-steps", type=int, default=600)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    torch.set_num_threads(1)

    seeds = episode_seeds([args.seed], args.episodes)
    runner = SB3Runner(args.model)
    errors = chunk_errors(runner, args.env, seeds, args.max_steps)
    outcome = {}
    for name, candidate in (("float32", SB3Runner(args.model)), ("bf16", SB3Runner(args.model, bf16=True))):
        result = evaluate(candidate, args.env, seeds=[args.seed], episodes=args.episodes, max_steps=args.max_steps,
                          progress=False)
        outcome[name] = {"success_rate": float(np.mean([e.success for e in result.episodes])),
                         "steps": [e.steps for e in result.episodes]}
    same = sum(a == b for a, b in zip(outcome["float32"]["steps"], outcome["bf16"]["steps"], strict=True))
    report = {"model": args.model, "env": args.env, "episodes": args.episodes, "seed": args.seed,
              "decisions": len(errors), "max_abs_error": max(errors), "median_abs_error": float(np.median(errors)),
              "p99_abs_error": float(np.percentile(errors, 99)), "success_float32": outcome["float32"]["success_rate"],
              "success_bf16": outcome["bf16"]["success_rate"], "episodes_of_equal_length": same}
    print(json.dumps(report, indent=2))
    if args.out:
        from pacact_sb3.evaluation.report import provenance

        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({**report, "provenance": provenance()}, indent=2))


if __name__ == "__main__":
    main()
