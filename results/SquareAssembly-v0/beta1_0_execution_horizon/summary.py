"""Session 45: summary.json of run.sh's validation (runs/s45/exec) and the variant its rule chooses::

    .venv/bin/python results/SquareAssembly-v0/beta1_0_execution_horizon/summary.py
"""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[3] / "benchmarks"))
from paired_success import paired, stage_seconds, successes  # noqa: E402

RUN, OUT, SEEDS = Path("runs/s45/exec"), Path(__file__).parent, (22, 32, 42)


def main() -> None:
    counts = {f"s{seed} {v}": sum(successes(RUN / f"val_s{seed}_{v}.json").values()) for seed in SEEDS
              for v in ("c4", "c2")}
    totals = {v: sum(counts[f"s{seed} {v}"] for seed in SEEDS) for v in ("c4", "c2")}
    summary = {
        "env_id": "SquareAssembly-v0", "validation_episodes": 60, "validation_reset_seed": 1000,
        "models": "runs/s44/beta1_0 final models (2.4e4 chunks, beta1 0, c = 4)",
        "validation_successes": counts, "validation_totals": totals,
        "validation_paired_c2_vs_c4": {f"s{seed}": paired(RUN / f"val_s{seed}_c4.json", RUN / f"val_s{seed}_c2.json")
                                       for seed in SEEDS},
        "rule": "the variant with more validation successes summed over the seeds goes to the test; a tie keeps c4",
        "chosen": "c2" if totals["c2"] > totals["c4"] else "c4",
        "stage_seconds": stage_seconds(RUN / "wall.txt"),
        "command": "run.sh validate 22 32 42; summary.py",
        "commit": "a434f5d",
        "machine": {"cpu_cores": 2, "gpu": None},
    }
    (OUT / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps({k: summary[k] for k in ("validation_successes", "validation_totals",
                                               "validation_paired_c2_vs_c4", "chosen")}, indent=1))


if __name__ == "__main__":
    main()
