"""Writes summary.json of results/SquareAssembly-v0/demonstrations_600 from session 30's evaluation files (runs/s30).

    .venv/bin/python results/SquareAssembly-v0/demonstrations_600/summarize.py
"""

import json
import re
import statistics
import subprocess
from pathlib import Path

RUNS = Path("runs/s30")
OUT = Path(__file__).parent / "summary.json"


def success(path: Path) -> float | None:
    """Success rate of an EvaluationResult (``episodes``) or a ``pacact eval`` results.json (``per_episode``)."""
    if not path.exists():
        return None
    data = json.loads(path.read_text())
    episodes = data["episodes"] if "episodes" in data else next(iter(data.values()))["per_episode"]
    return sum(bool(e["success"]) for e in episodes) / len(episodes)


def mean_std(values: dict[str, float]) -> dict[str, float]:
    xs = list(values.values())
    return {"mean": statistics.fmean(xs), "std": statistics.pstdev(xs)} if xs else {}


finals = {s: success(RUNS / f"eval_s{s}.json") for s in ("22", "32", "42")}
longer = {s: success(RUNS / "longer" / f"eval_s{s}.json") for s in ("22", "32")}
finals = {s: v for s, v in finals.items() if v is not None}
longer = {s: v for s, v in longer.items() if v is not None}
walls = dict(re.findall(r"^(?:WALL )?(\S+) (\d+) s$", (RUNS / "timings.txt").read_text(), re.M))
summary = {
    "command": "collect.sh, bc.sh a|b, rl.sh a|b, val200.sh, longer.sh 22|32 (this folder); then this script",
    "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip(),
    "env_id": "SquareAssembly-v0",
    "episodes": 150,
    "test_reset_seeds": [22, 32, 42],
    "bc": "runs/s30/bc600 (square_cpu, 6,000 steps, training seed 0, 600 demonstrations)",
    "bc_success": success(RUNS / "eval_bc600.json"),
    "bc_success_by_demonstrations": {"200 (runs/s29/bc_cos_s0)": success(Path("runs/s29/eval_bc.json")),
                                     "400": success(RUNS / "eval_bc400.json"),
                                     "600": success(RUNS / "eval_bc600.json")},
    "bc_validation_success_by_demonstrations": {n: success(RUNS / f"val_bc{n}" / "results.json")
                                                for n in ("200", "400", "600")},
    "chunks_per_seed": 12000,
    "final_success": finals,
    "final_success_mean_std": mean_std(finals),
    "continued_to_24000_chunks": {"final_success": longer, "mean_std": mean_std(longer)},
    "wall_seconds": {k: int(v) for k, v in walls.items()},
}
OUT.write_text(json.dumps(summary, indent=2) + "\n")
print(json.dumps(summary, indent=2))
