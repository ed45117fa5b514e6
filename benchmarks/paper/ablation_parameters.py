"""Parameter counts of the three ablation variants at a budget's architecture, without training.

The ablation experiment counts them on its own BC checkpoint; this gives them for any ACT checkpoint with the
budget's zoo section, e.g. the paper's network (the latency experiment's one-step checkpoint)::

    .venv/bin/python benchmarks/paper/ablation_parameters.py --checkpoint runs/reproduce/cpu/latency/act \\
        --budget paper --out results/reproduce/ablations/parameters_paper_architecture.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pacact_envs  # noqa: F401  (registers the env ids)

from pacact_sb3.evaluation.report import provenance
from pacact_sb3.evaluation.runners import LeRobotACTRunner
from pacact_sb3.reproduce import get_budget
from pacact_sb3.reproduce.experiments import n_action_steps, parameter_counts, zoo_run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--checkpoint", required=True, help="LeRobot ACT checkpoint (with the CVAE)")
    parser.add_argument("--budget", default="paper", help="whose zoo section gives c (n_action_steps)")
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    budget = get_budget(args.budget)
    run = zoo_run(budget, budget.ablation_task)
    env_kwargs = {**LeRobotACTRunner(args.checkpoint).env_kwargs(), "image_size": run.env_kwargs.get("image_size", 96)}
    chunk = n_action_steps(run.wrapper_specs)
    counts = parameter_counts(Path(args.checkpoint), budget.ablation_task, env_kwargs, chunk)
    for name, c in counts.items():
        print(f"{name:30s} actor {c['actor'] / 1e6:6.2f}M  critic {c['critic'] / 1e6:6.2f}M  "
              f"total {c['actor_critic'] / 1e6:6.2f}M")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({"checkpoint": args.checkpoint, "env_kwargs": env_kwargs,
                                              "n_action_steps": chunk, "parameters": counts,
                                              **provenance()}, indent=2))


if __name__ == "__main__":
    main()
