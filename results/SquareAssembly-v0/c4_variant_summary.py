"""Session 38: the summary.json of a `c4_variant.sh` experiment from its run folder's test evaluations, paired with
the control (the zoo preset: the 2.4·10⁴-chunk checkpoints of the same BC and seeds in runs/c4_48k, ../c4_4.8e4/),
the same runs at 4.8·10⁴ chunks, and the BCs::

    .venv/bin/python results/SquareAssembly-v0/c4_variant_summary.py runs/s38/lr2e6 \
        results/SquareAssembly-v0/lr_2e-6_c4 --commit fef5404

A variant trained to 4.8·10⁴ chunks takes ``--control 48k`` (the preset's runs at that budget as its control) and
``--against NAME=RUN_FOLDER`` pairs each seed with another variant's final model (e.g. the same runs at 2.4·10⁴).
"""

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[2] / "benchmarks"))
from paired_success import paired, stage_seconds, success_rate, successes  # noqa: E402

CONTROL = Path("runs/c4_48k")
BC_C2 = Path("runs/s39/exec/test_bc_c2.json")  # ../execution_horizon/: the BC executing 2 actions per chunk


def record(path: Path) -> dict:
    episodes = successes(path)
    return {"success": success_rate(path),
            "successful_reset_seeds": sorted(seed for seed, ok in episodes.items() if ok)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", type=Path, help="the variant's run folder (c4_variant.sh's first argument)")
    parser.add_argument("out", type=Path, help="the results folder that gets summary.json")
    parser.add_argument("--commit", required=True, help="the commit whose code the runs trained and evaluated with "
                        "(session 38's runs: fef5404)")
    parser.add_argument("--control", choices=["24k", "48k"], default="24k",
                        help="the preset's checkpoints the variant is compared with (its chunk budget)")
    parser.add_argument("--against", nargs="*", default=[], metavar="NAME=RUN_FOLDER",
                        help="other variants' run folders, paired seed by seed with this one")
    args = parser.parse_args()
    run = args.run
    seeds = sorted(path.stem.removeprefix("eval_final_s") for path in run.glob("eval_final_s*.json"))
    control = {"24k": "eval_24k_s{}.json", "48k": "eval_final_s{}.json"}[args.control]
    others = dict(item.split("=", 1) for item in args.against)
    comparisons = {}
    for seed in seeds:
        variant = run / f"eval_final_s{seed}.json"
        against = {"preset at 2.4e4": CONTROL / f"eval_24k_s{seed}.json",
                   "preset at 4.8e4": CONTROL / f"eval_final_s{seed}.json",
                   "BC at c = 4": CONTROL / "eval_bc_c4.json", "BC": CONTROL / "eval_bc.json",
                   "BC executing 2": BC_C2,
                   **{name: Path(folder) / f"eval_final_s{seed}.json" for name, folder in others.items()}}
        comparisons[seed] = {name: paired(path, variant) for name, path in against.items() if path.exists()}
        for name, result in comparisons[seed].items():
            print(f"seed {seed}: {run.name} vs {name}: {result}")
    summary = {
        "env_id": "SquareAssembly-v0", "episodes": 150, "test_reset_seeds": [22, 32, 42],
        "bc_success": record(CONTROL / "eval_bc.json")["success"],
        "bc_c4_success": record(CONTROL / "eval_bc_c4.json")["success"],
        "final_success": {seed: record(run / f"eval_final_s{seed}.json")["success"] for seed in seeds},
        "control": f"the preset's runs at {'2.4e4' if args.control == '24k' else '4.8e4'} chunks",
        "control_success": {seed: record(CONTROL / control.format(seed))["success"] for seed in seeds
                            if (CONTROL / control.format(seed)).exists()},
        "paired": comparisons,
        "evaluations": {f"final_s{seed}": record(run / f"eval_final_s{seed}.json") for seed in seeds},
        "stage_seconds": stage_seconds(run / "wall.txt"),
        "command": f"{args.out}/run.sh {' '.join(seeds)}; "
                   f"c4_variant_summary.py {run} {args.out} --commit {args.commit}"
                   + (" --control 48k" if args.control == "48k" else "")
                   + "".join(f" --against {item}" for item in args.against),
        "commit": args.commit,
        "machine": {"cpu_cores": 2, "gpu": None},
    }
    out = args.out / "summary.json"
    out.write_text(json.dumps(summary, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
