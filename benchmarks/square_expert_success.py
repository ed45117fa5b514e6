"""Scripted Square Assembly expert: success rate and episode length over randomized episodes.

Episode ``i`` resets the env with seed ``seed + i`` and seeds the expert likewise, as ``record_dataset`` does.

    .venv/bin/python benchmarks/square_expert_success.py --episodes 100 --variability 1.0
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from gymnasium.wrappers import TimeLimit
from pacact_envs.episodes import run_episode
from pacact_envs.square_assembly import SquareAssemblyEnv, SquareAssemblyExpert
from pacact_envs.square_assembly.env import EPISODE_STEPS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--variability", type=float, default=1.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=EPISODE_STEPS)
    parser.add_argument("--cameras", nargs="*", default=[], help="render these cameras too (default: none)")
    parser.add_argument("--image-size", type=int, default=84)
    args = parser.parse_args()

    env = SquareAssemblyEnv(cameras=tuple(args.cameras), image_size=args.image_size)
    limited = TimeLimit(env, args.max_steps)
    success, steps, peaks, failed = [], [], [], []
    forces: list[float] = []  # f_total at each step of the episode running
    start = time.perf_counter()
    for episode in range(args.episodes):
        seed = args.seed + episode
        expert = SquareAssemblyExpert(env, variability=args.variability, seed=seed)
        forces.clear()
        info, length = run_episode(limited, expert.reset, expert.act, seed,
                                   after_step=lambda info: forces.append(info["f_total"]))
        success.append(info["is_success"])
        steps.append(length)
        peaks.append(max(forces))
        if not info["is_success"]:
            failed.append((seed, expert.phase, info["n_regions_touched"]))
    elapsed = time.perf_counter() - start
    env.close()

    steps_arr = np.array(steps)
    ok = np.array(success)
    last_seed = args.seed + args.episodes - 1
    print(f"SquareAssembly-v0 expert, variability {args.variability}, seeds {args.seed}..{last_seed}")
    print(f"  success:    {ok.mean():.1%} ({ok.sum()}/{len(ok)})")
    mean_ok = steps_arr[ok].mean() if ok.any() else float("nan")
    print(f"  mean steps: {steps_arr.mean():.1f} (successful episodes: {mean_ok:.1f}; "
          f"min {steps_arr.min()}, max {steps_arr.max()})")
    print(f"  peak f_total (N): median {np.median(peaks):.1f}, max {np.max(peaks):.1f}")
    print(f"  env steps/s: {steps_arr.sum() / elapsed:.0f} (expert included; cameras: {list(args.cameras) or 'none'})")
    for seed, phase, stage in failed:
        print(f"  failed: seed {seed}, expert phase {phase!r}, progress stage {stage}")


if __name__ == "__main__":
    main()
