"""The success comparison (`pacact reproduce success`'s report: success.json, success.md, success.png) from
per-task results measured separately: each task's `pacact demo` summary (ACT (BC) and PAC-ACT's final models,
``results/<env>/summary.json``) and a `pacact eval` of Diffusion Policy on the same test episodes::

    .venv/bin/python benchmarks/paper/success_from_results.py --results results \\
        --diffusion MetalTouch-Contour-v0=runs/dp/Contour/eval_dp/results.json ... \\
        --out results/reproduce/success --note "where the rows come from"

Refuses an evaluation that did not run the budget's test episodes (its per-episode reset seeds).
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from pacact_sb3.evaluation.rollout import episode_seeds
from pacact_sb3.reproduce import get_budget
from pacact_sb3.reproduce.experiments import success_row, write_success
from pacact_sb3.reproduce.stages import Stages


def diffusion_success(path: Path, seeds: list[int]) -> float:
    """Success rate of the single policy in a `pacact eval` results.json, checked to be on ``seeds``."""
    results = json.loads(path.read_text())
    if len(results) != 1:
        raise ValueError(f"{path}: expected one evaluated policy, found {sorted(results)}")
    (result,) = results.values()
    ran = [e["seed"] for e in result["per_episode"]]
    if ran != seeds:
        raise ValueError(f"{path}: its {len(ran)} episodes are not the budget's {len(seeds)} test episodes")
    return float(result["success_rate"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--results", default="results", help="folder of the tasks' demo results (<env>/summary.json)")
    parser.add_argument("--diffusion", nargs="+", default=[], metavar="ENV=RESULTS_JSON",
                        help="a Diffusion Policy's `pacact eval` results.json per task")
    parser.add_argument("--budget", default="cpu")
    parser.add_argument("--out", required=True, help="report folder")
    parser.add_argument("--seconds", nargs="+", default=[], metavar="STAGE=SECONDS",
                        help="wall times of the stages behind the Diffusion Policy rows (those of the demos are "
                             "in results/README.md: their summaries time only the stages of their last run)")
    parser.add_argument("--note", default="", help="a line under the table")
    args = parser.parse_args()
    budget = get_budget(args.budget)
    seeds = episode_seeds(list(budget.eval_seeds), budget.eval_episodes)
    diffusion = dict(item.split("=", 1) for item in args.diffusion)
    unknown = set(diffusion) - set(budget.tasks)
    if unknown:
        raise SystemExit(f"--diffusion: {sorted(unknown)} not among the {budget.name} budget's tasks")
    seconds = {name: float(value) for name, value in (item.split("=", 1) for item in args.seconds)}
    rows = {}
    for env_id in budget.tasks:
        summary_file = Path(args.results) / env_id / "summary.json"
        if not summary_file.exists():
            continue
        rows[env_id] = success_row(json.loads(summary_file.read_text()),
                                   diffusion_success(Path(diffusion[env_id]), seeds) if env_id in diffusion else None)
    if not rows:
        raise SystemExit(f"no <env>/summary.json of the {budget.name} budget's tasks under {args.results}")
    with tempfile.TemporaryDirectory() as tmp:  # no stage runs here: its wall times are --seconds
        report = write_success(rows, Path(args.out), budget, Stages(Path(tmp), "success"), seconds, args.note)
    print((report / "success.md").read_text())


if __name__ == "__main__":
    main()
