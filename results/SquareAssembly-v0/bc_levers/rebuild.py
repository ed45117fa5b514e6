"""Sessions 50-52: rebuild.json, the 24k BCs of pretraining seeds 1 and 0 rebuilt, PAC-ACT from them, the seed-2 BC::

    pacact demo --env SquareAssembly-v0 --out runs/s46 ... --until collect   # the data (bc_levers/README)
    bash run.sh 24k 1 & bash run.sh 24k 2      # pretraining; then the evaluations present when this runs
    bash rl.sh 24k_s1 52                       # session 50
    bash rl.sh 24k_s1 22 42 & bash rl.sh 24k_s1 32   # session 51: the issue's seeds (rl.sh's rule), then 62
    bash rl.sh 24k_s2 22 42 & bash rl.sh 24k_s2 32   # session 51's second rule: from the seed-2 BC
    bash run.sh 24k 0   # session 52: the preset's seed rebuilt; rl.sh 24k_s0 22 42 beside its evaluations, then 32
    RUNS=runs/s55 bash run.sh 24k 1   # session 55: seed 1 a third time, on an AVX-512 machine
    .venv/bin/python results/SquareAssembly-v0/bc_levers/rebuild.py --commit COMMIT [--commit-51 C] [--commit-52 C]
        [--commit-55 C]

Session 49's machine was shut down with runs/s46 (the demo data, the BCs, every evaluation file), so summary.json
holds the only record of what it measured and is left as it is. The rebuilt seed-1 BC (and session 52's rebuild
of the preset's seed 0, against session 46's `24k`) is checked against that record: the same counts at each
evaluation (and, at c0 = 10 and c = 4, the same wins / losses against the reference BC's stored episodes) mean the
same BC; a rebuilt BC's models are checked so against the stored BC's of the same seeds (session 54 ran session 52's
seed-0 rebuild). Every evaluation's successful reset seeds are stored here, so that a later session can pair with them
without the files: on a machine without sessions 50-51's files (session 52's was cut off, session 53 redid its
rebuild on a fresh one) their sections are kept from the committed rebuild.json as they are. The issue's targets
are checked on seeds 22 / 32 / 42 from each BC: every model above the BC at c0 = 10, the mean >= 80% and >= that
BC + 25 points.
"""

import argparse
import json
import sys
from pathlib import Path

from scipy.stats import ttest_ind

sys.path.insert(0, str(Path(__file__).parents[3] / "benchmarks"))
from paired_success import paired, stage_seconds, success_rate, successes  # noqa: E402
from summary import RUN, mean_std, paired_with_reference  # noqa: E402

OUT = Path(__file__).parent
STORED = json.loads((OUT / "summary.json").read_text())
LABELS = ("val_c4", "test_c10", "test_c4", "test_c2")
# run.sh 24k SEED rebuilt on a later machine -> summary.json's variant of the same command (session 46 / 48)
REBUILT = {"24k_s1": "24k_s1", "24k_s0": "24k"}
S55 = Path("runs/s55")  # session 55's third build of seed 1 (RUNS=runs/s55 run.sh 24k 1)
# rl.sh VARIANT from a rebuilt BC -> summary.json's models of the same command from the stored BC
REBUILT_MODELS = {"24k_s1": "24k seed 1 c4 (rl.sh, session 49)", "24k_s0": "24k c4 (rl.sh)"}


def solved(path: Path) -> list[int]:
    return sorted(seed for seed, success in successes(path).items() if success)


def counted(path: Path) -> dict:
    """An evaluation's success count and its successful reset seeds."""
    seeds = solved(path)
    return {"successes": len(seeds), "successful_reset_seeds": seeds}


def welch_p(final: dict, stored: dict) -> float | None:
    """Welch's t-test p of the models' test success against stored models' (summary.json, another BC)."""
    ours, theirs = [row["success"] for row in final.values()], [row["success"] for row in stored.values()]
    return float(ttest_ind(ours, theirs, equal_var=False).pvalue) if len(ours) > 1 else None


def issue_targets(final: dict, bc_c10: float) -> dict:
    """Issue 13's targets on seeds 22 / 32 / 42: each above the BC (c0 = 10), mean >= 80% and >= BC + 25 points."""
    issue = mean_std(final, ("22", "32", "42"))
    if len(issue["seeds"]) < 3:
        return {**issue, "complete": False}
    return {**issue, "complete": True, "bc_c10": bc_c10, "bc_plus_25": bc_c10 + 0.25,
            "every_seed_above_bc": all(final[seed]["success"] > bc_c10 for seed in issue["seeds"]),
            "mean_at_least_80": issue["mean"] >= 0.80, "mean_at_least_bc_plus_25": issue["mean"] >= bc_c10 + 0.25}


def post_trained(variant: str, bc_evals: dict[str, Path]) -> dict:
    """PAC-ACT's final models from one BC (rl.sh VARIANT), paired with that BC and the reference BC, and the targets."""
    final = {}
    for seed in ("22", "32", "42", "52", "62"):
        path = RUN / f"rl_{variant}" / f"eval_final_s{seed}.json"
        if path.exists():
            final[seed] = {"success": success_rate(path), "successful_reset_seeds": solved(path),
                           "vs_reference_bc_c10": paired_with_reference(path, "bc"),
                           **{f"vs_bc_{label[5:]}": paired(bc, path) for label, bc in bc_evals.items()
                              if label != "val_c4"}}
            stored = STORED["pac_act"].get(REBUILT_MODELS.get(variant), {}).get("final", {}).get(seed)
            if stored:  # the same success and the same wins / losses against the reference BC: the same model
                row = final[seed]
                row["same_as_stored"] = (row["success"] == stored["success"]
                                         and row["vs_reference_bc_c10"] == stored["vs_reference_bc_c10"])
    return {"final": final, "all_seeds": mean_std(final, tuple(final)),
            "issue_targets": issue_targets(final, success_rate(bc_evals["test_c10"])),
            "welch_p_vs_stored_models": {name: welch_p(final, STORED["pac_act"][name]["final"])
                                         for name in ("24k c4 (rl.sh)", "24k seed 1 c4 (rl.sh, session 49)")}}


def rebuilt_bc(variant: str, run: Path = RUN) -> tuple[dict[str, Path], dict, bool]:
    """A rebuilt BC's evaluations present, their counts beside summary.json's, and whether they are the same BC's."""
    stored_bc = STORED["variants"][REBUILT[variant]]
    paths = {label: run / f"eval_{variant}_{label}.json" for label in LABELS}
    evals = {label: path for label, path in paths.items() if path.exists()}
    bc = {label: {**counted(path), "stored": stored_bc[label]} for label, path in evals.items()}
    for label, reference in (("test_c10", "bc"), ("test_c4", "bc_c4")):
        if label in evals:
            bc[label]["vs_reference"] = {"rebuilt": paired_with_reference(evals[label], reference),
                                         "stored": stored_bc[f"paired_{label[5:]}_vs_reference"]}
    same_bc = all(row["successes"] == row["stored"] for row in bc.values()) and all(
        row["vs_reference"]["rebuilt"] == row["vs_reference"]["stored"] for row in bc.values() if "vs_reference" in row)
    return evals, bc, same_bc


def sessions_50_51() -> dict:
    """Sessions 50-51's sections (seed-1 BC rebuilt, seed-2 BC, their models) from their files on this machine."""
    evals, bc, same_bc = rebuilt_bc("24k_s1")
    seed_2 = {label: RUN / f"eval_24k_s2_{label}.json" for label in LABELS}  # run.sh 24k 2: the BC's seed spread
    seed_2_bc = {label: {**counted(path),
                         **({"vs_seed_1": paired(evals[label], path)} if label in evals and label != "val_c4" else {})}
                 for label, path in seed_2.items() if path.exists()}
    return {"rebuilt_bc_seed_1": {"path": str(RUN / "bc_24k_s1"), "same_as_stored": same_bc, **bc},
            "bc_seed_2": {"path": str(RUN / "bc_24k_s2"), **seed_2_bc},
            # rl.sh 24k_s1 (52: session 50; 22 / 32 / 42 / 62: session 51) and rl.sh 24k_s2 (session 51's second rule)
            "pac_act_from_rebuilt_bc": post_trained("24k_s1", evals),
            "pac_act_from_seed_2_bc": post_trained("24k_s2", {label: path for label, path in seed_2.items()
                                                               if path.exists()})}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--commit", help="the commit whose code rebuilt the BCs (sessions 50-51)")
    parser.add_argument("--commit-51", help="the commit whose code ran session 51's models (rl.sh's rule)")
    parser.add_argument("--commit-52", help="the commit whose code rebuilt the seed-0 BC and its models (session 52)")
    parser.add_argument("--commit-55", help="the commit whose code rebuilt the seed-1 BC a third time (session 55)")
    args = parser.parse_args()
    record = json.loads((OUT / "rebuild.json").read_text()) if (OUT / "rebuild.json").exists() else {}
    if (RUN / "eval_24k_s1_test_c10.json").exists():
        if not args.commit:
            raise SystemExit("--commit is required when sessions 50-51's sections are computed from their files")
        sections, commits = sessions_50_51(), {"commit": args.commit, "commit_51": args.commit_51}
    elif "rebuilt_bc_seed_1" in record:  # their files went with session 51's machine: kept from the record as it is
        sections = {key: record[key] for key in ("rebuilt_bc_seed_1", "bc_seed_2", "pac_act_from_rebuilt_bc",
                                                 "pac_act_from_seed_2_bc")}
        commits = {"commit": record["commit"], "commit_51": record["commit_51"]}
    else:
        raise SystemExit(f"no evaluation of the rebuilt seed-1 BC in {RUN} (eval_24k_s1_*.json) nor in {OUT}")
    evals_0, bc_0, same_bc_0 = rebuilt_bc("24k_s0")  # session 52: run.sh 24k 0, the preset's own seed
    if evals_0:  # its models are paired with it once its c0 = 10 evaluation exists
        sections["rebuilt_bc_seed_0"] = {"path": str(RUN / "bc_24k_s0"), "same_as_stored": same_bc_0, **bc_0}
    if "test_c10" in evals_0:
        sections["pac_act_from_rebuilt_seed_0_bc"] = post_trained("24k_s0", evals_0)
    evals_55, bc_55, same_bc_55 = rebuilt_bc("24k_s1", S55)  # session 55: seed 1 rebuilt on an AVX-512 machine
    if evals_55:
        session_50 = sections["rebuilt_bc_seed_1"]
        info = json.loads((S55 / "bc_24k_s1" / "pretrain_info.json").read_text())
        sections["rebuilt_bc_seed_1_session_55"] = {
            "path": str(S55 / "bc_24k_s1"), "cpu_capability": info.get("cpu_capability"), "same_as_stored": same_bc_55,
            "same_as_session_50": all(row["successful_reset_seeds"] == session_50[label]["successful_reset_seeds"]
                                      for label, row in bc_55.items() if label in session_50), **bc_55}
    elif "rebuilt_bc_seed_1_session_55" in record:  # its files went with session 55's machine
        sections["rebuilt_bc_seed_1_session_55"] = record["rebuilt_bc_seed_1_session_55"]
    walls = [wall for wall in (RUN / "wall.txt", *sorted(RUN.glob("rl_24k_s*/wall.txt")), S55 / "wall.txt")
             if wall.exists()]
    summary = {
        "env_id": "SquareAssembly-v0", "test_episodes": 150, "validation_episodes": 30,
        # Not pooled with summary.json's seeds 22 / 32 / 42: they start from the stored BC, these from rebuilt ones.
        **sections,
        "stage_seconds": {**record.get("stage_seconds", {}), **{
            (f"{wall.parent.name} {stage}" if wall.parent != RUN else stage): seconds
            for wall in walls for stage, seconds in stage_seconds(wall).items()}},
        "command": "pacact demo --env SquareAssembly-v0 --out runs/s46 --demonstrations 600 --pretrain-preset "
                   "square_cpu --until collect; run.sh 24k 1 & run.sh 24k 2; rl.sh 24k_s1 52; (session 51) "
                   "rl.sh 24k_s1 22 42 & rl.sh 24k_s1 32, rl.sh 24k_s1 62; rl.sh 24k_s2 22 42 & rl.sh 24k_s2 32; "
                   "(session 52) run.sh 24k 0 & rl.sh 24k_s0 22 42, then rl.sh 24k_s0 32; (session 55) "
                   "RUNS=runs/s55 run.sh 24k 1; rebuild.py",
        **commits, "commit_52": args.commit_52 or record.get("commit_52"),
        "commit_55": args.commit_55 or record.get("commit_55"),
        "machine": {"cpu_cores": 2, "gpu": None},
    }
    (OUT / "rebuild.json").write_text(json.dumps(summary, indent=2) + "\n")
    for name in ("rebuilt_bc_seed_1", "rebuilt_bc_seed_0", "rebuilt_bc_seed_1_session_55"):
        if name in sections:
            print(f"{name} the same as stored: {sections[name]['same_as_stored']}; " + ", ".join(
                f"{label} {row['successes']} (stored {row['stored']})" for label, row in sections[name].items()
                if isinstance(row, dict)))
    models = {name: block for name, block in sections.items() if name.startswith("pac_act")}
    for name, block in models.items():
        for seed, row in block["final"].items():
            print(f"{name} seed {seed}: {row['success']:.1%}", {k: v for k, v in row.items() if k.startswith("vs_")})
        print(f"{name}: issue targets {block['issue_targets']}")


if __name__ == "__main__":
    main()
