"""Session 37: this folder's summary.json from runs/c4_48k's test evaluations (run.sh, bc.sh), and the paired tests.

    .venv/bin/python results/SquareAssembly-v0/c4_4.8e4/summarize.py

Each evaluation is kept as its success rate and the reset seeds of its successes, so later sessions can pair new
evaluations with these on the same 150 episodes (``benchmarks/paired_success.py`` reads the run folder's files).
"""

import json
from pathlib import Path

RUN = Path("runs/c4_48k")
SEEDS = ("22", "32", "42")  # 42: session 38's lane c
EVALS = {"bc": "eval_bc.json", "bc_c4": "eval_bc_c4.json"} | {
    f"{kind}_s{seed}": f"eval_{kind}_s{seed}.json" for seed in SEEDS for kind in ("24k", "final")}


def main() -> None:
    evaluations = {}
    for key, name in EVALS.items():
        if not (RUN / name).exists():
            continue
        episodes = json.loads((RUN / name).read_text())["episodes"]
        evaluations[key] = {"success": sum(e["success"] for e in episodes) / len(episodes),
                            "successful_reset_seeds": sorted(e["seed"] for e in episodes if e["success"])}
    final = {seed: evaluations[f"final_s{seed}"]["success"] for seed in SEEDS if f"final_s{seed}" in evaluations}
    summary = {
        "env_id": "SquareAssembly-v0", "episodes": 150, "test_reset_seeds": [22, 32, 42],
        "bc_success": evaluations["bc"]["success"], "bc_c4_success": evaluations["bc_c4"]["success"],
        "final_success": final, "checkpoint_24000_success": {
            seed: evaluations[f"24k_s{seed}"]["success"] for seed in SEEDS if f"24k_s{seed}" in evaluations},
        "evaluations": evaluations,
        "stage_seconds": json.loads((RUN / "timings.json").read_text()) | {
            line.split()[1]: float(line.split()[2]) for line in (RUN / "wall.txt").read_text().splitlines()},
        "command": "results/SquareAssembly-v0/c4_4.8e4/run.sh a|b|c; bc.sh 10; bc.sh 4; summarize.py",
        # the code the runs ran: 93ee55d (seeds 22, 32; session 37), fef5404 (seed 42, session 38), the same
        # pacact_sb3 and envs (the commits between change docs, comments, results/)
        "commit": "93ee55d",
        "machine": {"cpu_cores": 2, "gpu": None},
    }
    out = Path(__file__).parent / "summary.json"
    out.write_text(json.dumps(summary, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
