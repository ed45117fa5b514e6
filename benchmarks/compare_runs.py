"""A/B of PAC-ACT settings on the same training seeds: every run's *final* model on the test episodes.

Each ``--runs`` folder is a ``pacact train -f`` log folder (``<folder>/pac_ppo/<env>_s<seed>/``) trained with one
setting. For every run it evaluates ``final_model.zip`` on the test episodes (50 × seeds 22, 32, 42,
deterministic, limit 600; cached as ``test_final.json`` in the run folder) and prints, per setting, the test
success of each seed's final model, their mean ± std, the final-window validation mean (last 20% of the
evaluations) and how many seeds beat BC. Example (README, "Why post-training did not converge")::

    .venv/bin/python benchmarks/compare_runs.py --env MetalTouch-Contour-v0 --bc runs/bc/Contour/act \\
        --runs runs/ab/A runs/ab/C --out results/diagnosis/ab_contour.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from pacact_sb3.demo import _evaluate_one, _pool, final_window, validation_history
from pacact_sb3.metrics import PAPER_SEEDS


def success(result: dict) -> float:
    return float(np.mean([e["success"] for e in result["episodes"]]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", required=True)
    parser.add_argument("--bc", required=True, help="the BC checkpoint the runs started from")
    parser.add_argument("--runs", nargs="+", required=True, help="pacact train log folders, one per setting")
    parser.add_argument("--episodes", type=int, default=50, help="per test seed")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", help="write the table as JSON here")
    args = parser.parse_args()

    from pacact_sb3.evaluation.rollout import evaluate
    from pacact_sb3.evaluation.runners import LeRobotACTRunner

    bc_cache = Path(args.bc).with_name(Path(args.bc).name + "_test.json")
    if not bc_cache.exists():
        result = evaluate(LeRobotACTRunner(args.bc, name="ACT (BC)"), args.env, seeds=list(PAPER_SEEDS),
                          episodes=args.episodes, progress=False)
        bc_cache.write_text(json.dumps(result.to_dict()))
    bc = success(json.loads(bc_cache.read_text()))
    print(f"{args.env}: BC {bc:.1%} on {3 * args.episodes} test episodes")

    rows = {}
    with _pool(args.workers) as pool:
        jobs = {}  # (setting, run folder) -> the cached result, or a pending evaluation
        for folder in map(Path, args.runs):
            for run in sorted((folder / "pac_ppo").glob(f"{args.env}_s*")):
                cache = run / "test_final.json"
                if cache.exists():
                    jobs[(folder.name, run)] = json.loads(cache.read_text())
                elif (run / "final_model.zip").exists():
                    jobs[(folder.name, run)] = pool.submit(_evaluate_one, (str(run / "final_model.zip"), run.name,
                                                                            args.env, list(PAPER_SEEDS), args.episodes,
                                                                            None))  # the env's test limit
        for (setting, run), job in jobs.items():
            result = job if isinstance(job, dict) else job.result()
            (run / "test_final.json").write_text(json.dumps(result))
            seed = int(run.name.rsplit("_s", 1)[1])
            rows.setdefault(setting, {})[seed] = {"final_test": success(result),
                                                  "final_window_validation": final_window(validation_history(run))}
    print(f"{'setting':>10} | final test success per seed | mean ± std | seeds > BC | final-window validation")
    for setting, seeds in rows.items():
        finals = [v["final_test"] for v in seeds.values()]
        windows = [v["final_window_validation"] for v in seeds.values()]
        per_seed = ", ".join(f"{s}: {v['final_test']:.1%}" for s, v in sorted(seeds.items()))
        print(f"{setting:>10} | {per_seed} | {np.mean(finals):.1%} ± {np.std(finals):.1%} | "
              f"{sum(f > bc for f in finals)}/{len(finals)} | {np.mean(windows):.1%} ± {np.std(windows):.1%}")
    if args.out:
        Path(args.out).write_text(json.dumps({"env_id": args.env, "episodes": 3 * args.episodes, "bc_success": bc,
                                              "settings": rows}, indent=2))


if __name__ == "__main__":
    main()
