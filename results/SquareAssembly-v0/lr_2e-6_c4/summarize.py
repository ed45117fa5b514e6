"""Session 38: this folder's summary.json from runs/s38/lr2e6's test evaluations (run.sh), paired with the control
(lr 1e-6: the 2.4·10⁴-chunk checkpoints of the same BC and seeds in runs/c4_48k, ../c4_4.8e4/) and the BCs.

    .venv/bin/python results/SquareAssembly-v0/lr_2e-6_c4/summarize.py
"""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[3] / "benchmarks"))
from paired_success import paired, successes  # noqa: E402

RUN, CONTROL = Path("runs/s38/lr2e6"), Path("runs/c4_48k")
SEEDS = [s for s in ("22", "32", "42") if (RUN / f"eval_final_s{s}.json").exists()]


def record(path: Path) -> dict:
    episodes = successes(path)
    return {"success": sum(episodes.values()) / len(episodes),
            "successful_reset_seeds": sorted(seed for seed, ok in episodes.items() if ok)}


def main() -> None:
    comparisons = {}
    for seed in SEEDS:
        variant = RUN / f"eval_final_s{seed}.json"
        against = {"lr 1e-6 at 2.4e4": CONTROL / f"eval_24k_s{seed}.json",
                   "lr 1e-6 at 4.8e4": CONTROL / f"eval_final_s{seed}.json",
                   "BC at c = 4": CONTROL / "eval_bc_c4.json", "BC": CONTROL / "eval_bc.json"}
        comparisons[seed] = {name: paired(path, variant) for name, path in against.items() if path.exists()}
        for name, result in comparisons[seed].items():
            print(f"seed {seed}: lr 2e-6 vs {name}: {result}")
    summary = {
        "env_id": "SquareAssembly-v0", "episodes": 150, "test_reset_seeds": [22, 32, 42],
        "bc_success": record(CONTROL / "eval_bc.json")["success"],
        "bc_c4_success": record(CONTROL / "eval_bc_c4.json")["success"],
        "final_success": {seed: record(RUN / f"eval_final_s{seed}.json")["success"] for seed in SEEDS},
        "control_success": {seed: record(CONTROL / f"eval_24k_s{seed}.json")["success"] for seed in SEEDS
                            if (CONTROL / f"eval_24k_s{seed}.json").exists()},
        "paired": comparisons,
        "evaluations": {f"final_s{seed}": record(RUN / f"eval_final_s{seed}.json") for seed in SEEDS},
        "stage_seconds": {line.split()[1]: float(line.split()[2])
                          for line in (RUN / "wall.txt").read_text().splitlines()},
        "command": "results/SquareAssembly-v0/lr_2e-6_c4/run.sh 22; summarize.py",
        "commit": "fef5404",  # the pacact_sb3 code the runs ran (session 38 changed benchmarks/ and docs meanwhile)
        "machine": {"cpu_cores": 2, "gpu": None},
    }
    out = Path(__file__).parent / "summary.json"
    out.write_text(json.dumps(summary, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
