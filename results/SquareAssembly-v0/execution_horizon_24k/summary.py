"""Session 47: summary.json of run.sh (runs/s47/exec): the validation, the variant its rule chooses and, once run,
that variant on the test episodes beside the same models at c = 4 and the BC (runs/s47/demo_square_24k, and the
BC at c = 2 from ../bc_levers' runs/s46)::

    .venv/bin/python results/SquareAssembly-v0/execution_horizon_24k/summary.py
"""

import json
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[3] / "benchmarks"))
from paired_success import paired, stage_seconds, success_rate, successes  # noqa: E402

RUN, DEMO, OUT, SEEDS = Path("runs/s47/exec"), Path("runs/s47/demo_square_24k"), Path(__file__).parent, (22, 32, 42)
BC = {"BC c0=10": DEMO / "eval_bc.json", "BC c2": Path("runs/s46/eval_24k_test_c2.json")}


def main() -> None:
    counts = {f"s{seed} {v}": sum(successes(RUN / f"val_s{seed}_{v}.json").values()) for seed in SEEDS
              for v in ("c4", "c2")}
    totals = {v: sum(counts[f"s{seed} {v}"] for seed in SEEDS) for v in ("c4", "c2")}
    chosen = "c2" if totals["c2"] > totals["c4"] else "c4"
    test = dict(BC)
    test |= {f"s{seed} c4": DEMO / f"eval_final_s{seed}.json" for seed in SEEDS}
    test |= {f"s{seed} c2": RUN / f"test_s{seed}_c2.json" for seed in SEEDS if (RUN / f"test_s{seed}_c2.json").exists()}
    rates = {name: success_rate(path) for name, path in test.items()}
    pairs = [(f"s{seed} c2", other) for seed in SEEDS for other in (f"s{seed} c4", "BC c2", "BC c0=10")]
    summary = {
        "env_id": "SquareAssembly-v0", "models": f"{DEMO} final models (square_cpu_24k BC, 2.4e4 chunks, c = 4)",
        "validation_episodes": 60, "validation_reset_seed": 1000,
        "validation_successes": counts, "validation_totals": totals,
        "validation_paired_c2_vs_c4": {f"s{seed}": paired(RUN / f"val_s{seed}_c4.json", RUN / f"val_s{seed}_c2.json")
                                       for seed in SEEDS},
        "rule": "the variant with more validation successes summed over the seeds goes to the test; a tie keeps c4",
        "chosen": chosen,
        "test_episodes": 150, "test_reset_seeds": list(SEEDS), "test": rates,
        "test_mean_std": {v: [statistics.mean(rates[f"s{s} {v}"] for s in SEEDS),
                              statistics.pstdev(rates[f"s{s} {v}"] for s in SEEDS)]
                          for v in ("c4", "c2") if all(f"s{s} {v}" in rates for s in SEEDS)},
        "paired": {f"{a} vs {b}": paired(test[b], test[a]) for a, b in pairs if a in test and b in test},
        "stage_seconds": stage_seconds(RUN / "wall.txt"),
        "command": "run.sh validate 22 32; run.sh validate 42; summary.py (c4 chosen: no test run)",
        "commit": "510793f",
        "machine": {"cpu_cores": 2, "gpu": None},
    }
    (OUT / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps({k: summary[k] for k in ("validation_successes", "validation_totals", "validation_paired_c2_vs_c4",
                                               "chosen", "test",
                                               "test_mean_std", "paired")}, indent=1))


if __name__ == "__main__":
    main()
