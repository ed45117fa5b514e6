"""Scripted-expert success rate and peak contact force over randomized episodes, per Metal Touch task.

    .venv/bin/python benchmarks/expert_success.py --episodes 100 --variability 1.0
"""

from __future__ import annotations

import argparse

import numpy as np
from gymnasium.wrappers import TimeLimit
from pacact_envs import METAL_TOUCH, METAL_TOUCH_IDS
from pacact_envs.episodes import run_episode
from pacact_envs.metal_touch import FORCE_RANGE, MetalTouchEnv, MetalTouchExpert


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--variability", type=float, default=1.0)
    args = parser.parse_args()
    print("| task | success | peak f_total in band | peak f_total min / median / max (N) | mean steps |")
    print("|---|---:|---:|---|---:|")
    forces: list[float] = []  # f_total at each step of the episode running
    for env_id, task in METAL_TOUCH_IDS.items():
        env = MetalTouchEnv(task=task, cameras=())
        expert = MetalTouchExpert(env, variability=args.variability, seed=0)
        limited = TimeLimit(env, METAL_TOUCH.eval_max_steps)
        success, peaks, steps = [], [], []
        for episode in range(args.episodes):
            forces.clear()
            info, length = run_episode(limited, expert.reset, expert.act, episode,
                                       after_step=lambda info: forces.append(info["f_total"]))
            success.append(info["is_success"])
            peaks.append(max(forces))
            steps.append(length)
        peaks = np.array(peaks)
        in_band = np.mean((peaks >= FORCE_RANGE[0]) & (peaks <= FORCE_RANGE[1]))
        print(f"| {env_id} | {np.mean(success):.0%} | {in_band:.0%} | {peaks.min():.1f} / {np.median(peaks):.1f} / "
              f"{peaks.max():.1f} | {np.mean(steps):.1f} |")


if __name__ == "__main__":
    main()
