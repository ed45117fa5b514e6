"""Scripted-expert success rate and peak contact force over randomized episodes, per Metal Touch task.

    .venv/bin/python benchmarks/expert_success.py --episodes 100 --variability 1.0
"""

from __future__ import annotations

import argparse

import numpy as np
from pacact_envs import METAL_TOUCH, METAL_TOUCH_IDS
from pacact_envs.metal_touch import FORCE_RANGE, MetalTouchEnv, MetalTouchExpert


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--variability", type=float, default=1.0)
    args = parser.parse_args()
    print("| task | success | peak f_total in band | peak f_total min / median / max (N) | mean steps |")
    print("|---|---:|---:|---|---:|")
    for env_id, task in METAL_TOUCH_IDS.items():
        env = MetalTouchEnv(task=task, cameras=())
        expert = MetalTouchExpert(env, variability=args.variability, seed=0)
        success, peaks, steps = [], [], []
        for episode in range(args.episodes):
            obs, _ = env.reset(seed=episode)
            expert.reset()
            peak = 0.0
            for step in range(1, METAL_TOUCH.eval_max_steps + 1):  # noqa: B007  (step is read after the loop)
                obs, _, terminated, truncated, info = env.step(expert.act(obs))
                peak = max(peak, info["f_total"])
                if terminated or truncated:
                    break
            success.append(info["is_success"])
            peaks.append(peak)
            steps.append(step)
        peaks = np.array(peaks)
        in_band = np.mean((peaks >= FORCE_RANGE[0]) & (peaks <= FORCE_RANGE[1]))
        print(f"| {env_id} | {np.mean(success):.0%} | {in_band:.0%} | {peaks.min():.1f} / {np.median(peaks):.1f} / "
              f"{peaks.max():.1f} | {np.mean(steps):.1f} |")


if __name__ == "__main__":
    main()
