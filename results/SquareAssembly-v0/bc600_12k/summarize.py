"""Writes summary.json of results/SquareAssembly-v0/bc600_12k from session 31's evaluation files (runs/s31) and
session 30's 6,000-step BC and its PAC-ACT runs (runs/s30).

    .venv/bin/python results/SquareAssembly-v0/bc600_12k/summarize.py
"""

import json
import re
import statistics
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, "benchmarks")
from paired_success import paired, success_rate  # noqa: E402

S30, S31, RL = Path("runs/s30"), Path("runs/s31"), Path("runs/s31/bc12k")
OUT = Path(__file__).parent / "summary.json"


def validation(folder: Path) -> float:
    (result,) = json.loads((folder / "results.json").read_text()).values()
    return sum(e["success"] for e in result["per_episode"]) / len(result["per_episode"])


def walls(path: Path) -> dict[str, int]:
    return {k: int(v) for k, v in re.findall(r"^WALL (\S+) (\d+) s$", path.read_text(), re.M)}


BCS = {"6000 steps, seed 0 (runs/s30/bc600)": (S30 / "eval_bc600.json", S30 / "val_bc600"),
       "6000 steps, seed 1 (runs/s31/bc600_s1)": (S31 / "eval_bc600_s1.json", S31 / "val_bc600_s1"),
       "12000 steps, seed 0 (runs/s31/bc600_12k)": (S31 / "eval_bc600_12k.json", S31 / "val_bc600_12k")}
seeds = [s for s in ("22", "32", "42") if (RL / f"eval_s{s}.json").exists()]
finals = {s: success_rate(RL / f"eval_s{s}.json") for s in seeds}
summary = {
    "command": "bc.sh a & bc.sh b, then rl_12k.sh 22 & rl_12k.sh 32, then rl_12k.sh 42 (this folder), then this script",
    "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip(),
    "env_id": "SquareAssembly-v0",
    "episodes": 150,
    "test_reset_seeds": [22, 32, 42],
    "dataset": "runs/s30/dataset600 (600 expert demonstrations, 92,578 frames)",
    "bc_test_success": {name: success_rate(test) for name, (test, _) in BCS.items()},
    "bc_validation_success": {name: validation(val) for name, (_, val) in BCS.items()},
    "bc_paired_vs_6000_seed_0": {name: paired(S30 / "eval_bc600.json", test) for name, (test, _) in
                                 list(BCS.items())[1:]},
    "bc": "runs/s31/bc600_12k (chosen on validation)",
    "bc_success": success_rate(S31 / "eval_bc600_12k.json"),
    "chunks_per_seed": 12032,
    "final_success": finals,
    "final_success_mean_std": ({"mean": statistics.fmean(finals.values()), "std": statistics.pstdev(finals.values())}
                               if finals else {}),
    "vs_bc": {s: paired(S31 / "eval_bc600_12k.json", RL / f"eval_s{s}.json") for s in seeds},
    "vs_pac_act_from_the_6000_step_bc": {s: paired(S30 / f"eval_s{s}.json", RL / f"eval_s{s}.json") for s in seeds},
    "wall_seconds": {**{k: v for k, v in walls(S31 / "timings.txt").items() if "bc600" in k},
                     **(walls(RL / "timings.txt") if (RL / "timings.txt").exists() else {})},
}
OUT.write_text(json.dumps(summary, indent=2) + "\n")
print(json.dumps(summary, indent=2))
