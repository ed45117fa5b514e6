"""Session 39: summary.json of run.sh's evaluations (runs/s39/exec) beside the same models and BC at c = 4 and c0 = 10
(runs/c4_48k), with the paired tests::

    .venv/bin/python results/SquareAssembly-v0/execution_horizon/summary.py
"""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[3] / "benchmarks"))
from paired_success import paired, stage_seconds, success_rate  # noqa: E402

RUN, CONTROL, OUT = Path("runs/s39/exec"), Path("runs/c4_48k"), Path(__file__).parent


def main() -> None:
    test = {"BC c0=10": CONTROL / "eval_bc.json", "BC c4": CONTROL / "eval_bc_c4.json"}
    test |= {f"BC {v}": RUN / f"test_bc_{v}.json" for v in ("c2", "c1")}
    for seed in (22, 32, 42):
        test |= {f"2.4e4 s{seed} c4": CONTROL / f"eval_24k_s{seed}.json",
                 f"2.4e4 s{seed} c2": RUN / f"test_s{seed}_c2.json",
                 f"4.8e4 s{seed} c4": CONTROL / f"eval_final_s{seed}.json",
                 f"4.8e4 s{seed} c2": RUN / f"test_s48k{seed}_c2.json"}
    test = {name: path for name, path in test.items() if path.exists()}
    pairs = [("BC c2", "BC c4"), ("BC c2", "BC c0=10"), ("BC c1", "BC c2")]
    for seed in (22, 32, 42):
        for budget in ("2.4e4", "4.8e4"):
            pairs += [(f"{budget} s{seed} c2", f"{budget} s{seed} c4"), (f"{budget} s{seed} c2", "BC c2"),
                      (f"{budget} s{seed} c4", "BC c2")]
    summary = {
        "env_id": "SquareAssembly-v0", "episodes": 150, "test_reset_seeds": [22, 32, 42],
        "validation": {path.stem: success_rate(path) for path in sorted(RUN.glob("val_*.json"))},
        "validation_episodes": 60, "validation_reset_seed": 1000,
        "test": {name: success_rate(path) for name, path in test.items()},
        "paired": {f"{a} vs {b}": paired(test[b], test[a]) for a, b in pairs if a in test and b in test},
        "stage_seconds": stage_seconds(RUN / "wall.txt"),
        "command": "run.sh validate 22 32; run.sh test c2 22 32 42; run.sh test-final c2 22 32 42; "
                   "run.sh test-bc c2; run.sh test-bc c1 (session 40); summary.py",
        "note": "test_bc_c1's wall time includes a 4,644 s pause (SIGSTOP, to keep two processes on the 2 cores): "
                "~990 s of running",
        "commit": "1929ac0",
        "machine": {"cpu_cores": 2, "gpu": None},
    }
    (OUT / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    for name, value in summary["test"].items():
        print(f"{name:18s} {value:.1%}")
    for name, value in summary["paired"].items():
        print(f"{name}: {value}")


if __name__ == "__main__":
    main()
