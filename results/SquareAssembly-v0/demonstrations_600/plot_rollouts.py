"""rollouts.png: the stochastic training rollouts' success (SB3's mean over the last 100 episodes) against chunk
steps, PAC-ACT from the 200-demonstration BC (session 29's control, runs/s29/control) and from the 600-demonstration
BC (runs/s30, with runs/s30/longer's continuations to 2.4e4 chunks).

    .venv/bin/python results/SquareAssembly-v0/demonstrations_600/plot_rollouts.py
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from pacact_sb3.reproduce.trajectory import rollout_success

RUNS = {"200 demonstrations (BC 46.7%)": ["runs/s29/control/logs"],
        "600 demonstrations (BC 43.3%)": ["runs/s30/logs", "runs/s30/longer/logs"]}


def curve(run_dirs: list[str], seed: int) -> tuple[list[int], list[float]]:
    points: dict[float, float] = {}  # a continued run's folder holds a copy of the first part's log: keyed by step
    for logs in run_dirs:
        points.update(rollout_success(Path(f"{logs}/pac_ppo/SquareAssembly-v0_s{seed}")))
    steps = sorted(points)
    return steps, [points[s] for s in steps]


fig, ax = plt.subplots(figsize=(7, 4))
for (label, dirs), color in zip(RUNS.items(), ("tab:gray", "tab:blue"), strict=True):
    for seed, style in zip((22, 32, 42), ("-", "--", ":"), strict=True):
        steps, values = curve(dirs, seed)
        if steps:
            ax.plot(steps, values, style, color=color, label=f"{label}, seed {seed}")
ax.set_xlabel("chunk steps")
ax.set_ylabel("training rollout success (last 100 episodes)")
ax.set_title("SquareAssembly-v0: PAC-ACT's stochastic rollouts")
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(Path(__file__).parent / "rollouts.png", dpi=120)
