"""Session 46: summary.json of run.sh's evaluations (runs/s46), paired with the preset's BC (the per-episode
results stored in ../c4_4.8e4/summary.json, the rebuilt BC of runs/c4_48k: the same data, preset and seed)::

    .venv/bin/python results/SquareAssembly-v0/bc_levers/summary.py --commit COMMIT
"""

import argparse
import json
import sys
from pathlib import Path
from statistics import mean, pstdev

from scipy.stats import ttest_ind

sys.path.insert(0, str(Path(__file__).parents[3] / "benchmarks"))
from paired_success import paired, paired_episodes, stage_seconds, success_rate, successes  # noqa: E402

RUN, OUT = Path("runs/s46"), Path(__file__).parent
REFERENCE = json.loads((OUT.parent / "c4_4.8e4" / "summary.json").read_text())["evaluations"]
# The zoo preset's nine final models (2.4·10⁴ chunks) from square_cpu's BC, ../beta1_0_c4_run2/switch_rule.txt.
CONTROL = [n / 150 for n in (122, 121, 123, 115, 123, 121, 123, 122, 126)]
FROM_36K = "36k c4 (rl.sh, session 48)"  # the PAC-ACT runs from the 36k BC (session 48's rule in rl.sh)
FROM_24K_S1 = "24k seed 1 c4 (rl.sh, session 49)"  # from the 24k BC of pretraining seed 1 (session 49's rule)
TEST_SEEDS = [seed * 10_000 + i for seed in (22, 32, 42) for i in range(50)]


def paired_with_reference(path: Path, reference: str) -> dict:
    """Wins / losses / p of an evaluation against a stored reference evaluation's successful reset seeds."""
    ours, theirs = successes(path), set(REFERENCE[reference]["successful_reset_seeds"])
    if sorted(ours) != TEST_SEEDS:
        raise ValueError(f"{path} does not hold the 150 test episodes")
    return paired_episodes({seed: seed in theirs for seed in TEST_SEEDS}, ours)


def mean_std(final: dict, seeds: tuple[str, ...]) -> dict:
    """Mean and population std (as the project reports) of final models' test success over the seeds present."""
    rates = [final[seed]["success"] for seed in seeds if seed in final]
    return {"seeds": [seed for seed in seeds if seed in final], "mean": mean(rates) if rates else None,
            "std": pstdev(rates) if rates else None}


def rl_summary(run: Path, variant: str, hard: list[int]) -> dict:
    """The final models of one rl.sh / rl_c2.sh run: test success per training seed, paired with the BCs."""
    final = {}
    for seed in (22, 32, 42, 52, 62):  # 52 / 62: a second draw of rl.sh, started once 22 / 32 / 42 were in
        path = run / f"eval_final_s{seed}.json"
        if path.exists():
            bcs = {label: RUN / f"eval_{variant}_test_{label}.json" for label in ("c10", "c4", "c2")}
            final[str(seed)] = {"success": success_rate(path),
                                "rl_hard_core_solved": sum(successes(path)[k] for k in hard),
                                "vs_reference_bc_c10": paired_with_reference(path, "bc"),
                                **{f"vs_bc_{label}": paired(bc, path) for label, bc in bcs.items() if bc.exists()}}

    welch = ttest_ind([row["success"] for row in final.values()], CONTROL, equal_var=False) if final else None
    return {"final": final, "issue_seeds": mean_std(final, ("22", "32", "42")),
            "all_seeds": mean_std(final, tuple(final)),
            "control_nine_models": {"success": CONTROL, "welch_p": float(welch.pvalue) if welch else None},
            "stage_seconds": stage_seconds(run / "wall.txt") if (run / "wall.txt").exists() else {}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--commit", required=True, help="the commit whose code trained and evaluated the BCs")
    parser.add_argument("--commit-36k", default=None, help="the commit of the 36k variant (session 47)")
    parser.add_argument("--commit-24k-s1", default=None,
                        help="the commit of the PAC-ACT runs from the 24k seed-1 BC (session 49)")
    args = parser.parse_args()
    # The RL ceiling's hard core here: test episodes failed by all three preset PAC-ACT models of the reference BC.
    rl_models = [set(REFERENCE[f"24k_s{seed}"]["successful_reset_seeds"]) for seed in (22, 32, 42)]
    hard = [seed for seed in TEST_SEEDS if not any(seed in solved for solved in rl_models)]
    reference_c4 = set(REFERENCE["bc_c4"]["successful_reset_seeds"])
    variants, bc_24k = {}, {label: RUN / f"eval_24k_{label}.json" for label in ("test_c10", "test_c4", "test_c2")}
    for variant in ("24k", "cvae", "36k", "24k_s1", "24k_s2"):  # 24k_sN: run.sh 24k N, another pretraining seed
        evals = {label: RUN / f"eval_{variant}_{label}.json" for label in ("val_c4", "test_c10", "test_c4", "test_c2")}
        row = {label: sum(successes(path).values()) for label, path in evals.items() if path.exists()}
        if evals["test_c10"].exists():
            row["paired_c10_vs_reference"] = paired_with_reference(evals["test_c10"], "bc")
        if evals["test_c4"].exists():
            row["paired_c4_vs_reference"] = paired_with_reference(evals["test_c4"], "bc_c4")
            row["rl_hard_core_solved_c4"] = sum(successes(evals["test_c4"])[seed] for seed in hard)
        if row and variant not in ("24k", "cvae"):  # against 24k: 36,000 steps or another seed, the same episodes
            row["paired_vs_24k"] = {label: paired(bc_24k[label], path) for label, path in evals.items()
                                    if label != "val_c4" and path.exists() and bc_24k[label].exists()}
        if row:
            variants[variant] = row
    runs = {"24k c4 (rl.sh)": (RUN / "rl_24k", "24k"), "24k c2 (rl_c2.sh)": (RUN / "rl_24k_c2", "24k"),
            FROM_36K: (RUN / "rl_36k", "36k"), FROM_24K_S1: (RUN / "rl_24k_s1", "24k_s1")}
    rl = {name: rl_summary(run, variant, hard) for name, (run, variant) in runs.items()
          if any(run.glob("eval_final_s*.json"))}
    stored = json.loads((OUT / "summary.json").read_text()) if (OUT / "summary.json").exists() else {}
    gone = [name for name in stored.get("variants", {}) if name not in variants] + [
        f"{name} s{seed}" for name, row in stored.get("pac_act", {}).items() for seed in row["final"]
        if seed not in rl.get(name, {}).get("final", {})]
    if gone:  # e.g. session 49's machine, shut down with runs/s46: summary.json is then the only record
        raise SystemExit(f"summary.json holds results whose evaluation files are not in {RUN}: {', '.join(gone)}; "
                         "not overwriting it (session 50's rebuild writes rebuild.py's rebuild.json instead)")
    for name in (FROM_36K, FROM_24K_S1):  # rl.sh's session-48 / 49 rules: against the 24k BC's final models
        if name not in rl:
            continue
        models_24k, models = rl["24k c4 (rl.sh)"]["final"], rl[name]["final"]
        rl[name]["vs_24k_models"] = {
            "welch_p": float(ttest_ind([r["success"] for r in models.values()],
                                       [r["success"] for r in models_24k.values()], equal_var=False).pvalue)
            if len(models) > 1 else None,
            "same_seed": {seed: paired(RUN / "rl_24k" / f"eval_final_s{seed}.json",
                                       runs[name][0] / f"eval_final_s{seed}.json") for seed in models}}
    summary = {
        "env_id": "SquareAssembly-v0", "test_episodes": 150, "validation_episodes": 30, "validation_reset_seed": 1000,
        "reference": {"test_c10": len(REFERENCE["bc"]["successful_reset_seeds"]),
                      "test_c4": len(reference_c4), "val_c4": 19,  # the demo's validation (README, Square)
                      "rl_hard_core_solved_c4": sum(seed in reference_c4 for seed in hard)},
        "rl_hard_core": {"definition": "test episodes failed by all three preset PAC-ACT models (2.4e4 chunks) of the "
                         "reference BC (../c4_4.8e4/)", "episodes": len(hard)},
        "variants": variants,
        "pac_act": rl,
        "stage_seconds": stage_seconds(RUN / "wall.txt"),
        "command": "pacact demo --env SquareAssembly-v0 --out runs/s46 --demonstrations 600 --pretrain-preset "
                   "square_cpu --until collect; run.sh 24k & run.sh cvae; (session 47) run.sh 36k; (session 48) "
                   "rl.sh 36k, run.sh 24k 1; (session 49) rl.sh 24k_s1, run.sh 24k 2; summary.py",
        "commit": args.commit, "commit_36k": args.commit_36k, "commit_24k_s1": args.commit_24k_s1,
        "machine": {"cpu_cores": 2, "gpu": None},
    }
    (OUT / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
