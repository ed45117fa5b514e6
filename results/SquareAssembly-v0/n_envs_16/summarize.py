"""Writes summary.json of results/SquareAssembly-v0/n_envs_16 from session 31's evaluation files (runs/s31) and the
control's (session 30, runs/s30/longer: the same BC, 4 envs, 2.4·10⁴ chunks).

    .venv/bin/python results/SquareAssembly-v0/n_envs_16/summarize.py
"""

import json
import re
import statistics
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, "benchmarks")
from paired_success import paired, success_rate  # noqa: E402

RUNS, CONTROL, BC = Path("runs/s31"), Path("runs/s30/longer"), Path("runs/s30/eval_bc600.json")
OUT = Path(__file__).parent / "summary.json"


def mean_std(values: dict[str, float]) -> dict[str, float]:
    return {"mean": statistics.fmean(values.values()), "std": statistics.pstdev(values.values())}


seeds = [s for s in ("22", "32", "42") if (RUNS / f"eval_s{s}.json").exists()]
finals = {s: success_rate(RUNS / f"eval_s{s}.json") for s in seeds}
control = {s: success_rate(CONTROL / f"eval_s{s}.json") for s in seeds}
walls = dict(re.findall(r"^WALL (\S+) (\d+) s$", (RUNS / "timings.txt").read_text(), re.M))
summary = {
    "command": "n16.sh a & n16.sh b (this folder; lane a's seed 42 was stopped after seeds 22/32), then this script",
    "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip(),
    "env_id": "SquareAssembly-v0",
    "episodes": 150,
    "test_reset_seeds": [22, 32, 42],
    "bc": "runs/s30/bc600 (square_cpu, 6,000 steps, training seed 0, 600 demonstrations)",
    "bc_success": success_rate(BC),
    "change": "n_envs 16 (paper) instead of 4: 1,024 chunks per PPO update instead of 256",
    "chunks_per_seed": 23552,
    "control_chunks_per_seed": 24064,
    "final_success": finals,
    "final_success_mean_std": mean_std(finals),
    "control_final_success": control,
    "control_final_success_mean_std": mean_std(control),
    "vs_control": {s: paired(CONTROL / f"eval_s{s}.json", RUNS / f"eval_s{s}.json") for s in seeds},
    "vs_bc": {s: paired(BC, RUNS / f"eval_s{s}.json") for s in seeds},
    "wall_seconds": {k: int(v) for k, v in walls.items() if k.startswith(("train_s", "test_s"))},
}
OUT.write_text(json.dumps(summary, indent=2) + "\n")
print(json.dumps(summary, indent=2))
