"""Session 55: summary.json of run.sh's critic warm-up runs from the preset's BC, beside the preset's models of the
same BC and seeds (runs/s46/rl_24k_s0, session 54's rebuild, the same models as session 46's) and that BC::

    .venv/bin/python results/SquareAssembly-v0/critic_warmup/summary.py --commit COMMIT

The first rule (run.sh): the zoo cpu section adopts the warm-up only if its 60-episode validation total over seeds
22 / 32 / 42 is above the preset's 165 (../execution_horizon_24k/summary.json). The second (validate150.sh, written
after the first had said no): the same on 150 new validation episodes per model, both arms evaluated. The test
figures are reported whatever they are.
"""

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[3] / "benchmarks"))
sys.path.insert(0, str(Path(__file__).parents[1] / "bc_levers"))
from paired_success import paired, stage_seconds, success_rate, successes  # noqa: E402
from rebuild import solved, welch_p  # noqa: E402
from summary import mean_std  # noqa: E402

RUN, CONTROL, BC = Path("runs/s55/warmup"), Path("runs/s46/rl_24k_s0"), Path("runs/s46")
VAL150 = Path("runs/s55/val150")  # validate150.sh: 150 new validation episodes per model, both arms
OUT = Path(__file__).parent
PRESET_VALIDATION = json.loads((OUT.parent / "execution_horizon_24k" / "summary.json").read_text())
# The preset's five models of this BC (session 46: seeds 22 / 32 / 42 / 52 / 62), success only for 52 / 62
PRESET_FIVE = json.loads((OUT.parent / "bc_levers" / "summary.json").read_text())["pac_act"]["24k c4 (rl.sh)"]["final"]
ISSUE_SEEDS = ("22", "32", "42")


def model(seed: str) -> dict:
    """One warm-up model: test and validation success, paired with the preset's model of its seed and the BC."""
    test = RUN / f"eval_final_s{seed}.json"
    row = {"success": success_rate(test), "successful_reset_seeds": solved(test)}
    validation = RUN / f"val_final_s{seed}.json"
    if validation.exists():
        row["validation_successes"] = sum(successes(validation).values())
        row["validation_preset"] = PRESET_VALIDATION["validation_successes"].get(f"s{seed} c4")
    preset = CONTROL / f"eval_final_s{seed}.json"
    if preset.exists():
        row["vs_preset_same_seed"] = paired(preset, test)
    row["preset_same_seed"] = PRESET_FIVE[seed]["success"] if seed in PRESET_FIVE else None
    for c in ("10", "4", "2"):
        row[f"vs_bc_c{c}"] = paired(BC / f"eval_24k_s0_test_c{c}.json", test)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--commit", required=True, help="the commit whose code trained and evaluated the runs")
    args = parser.parse_args()
    seeds = sorted(path.stem.removeprefix("eval_final_s") for path in RUN.glob("eval_final_s*.json"))
    final = {seed: model(seed) for seed in seeds}
    preset = {seed: PRESET_FIVE[seed]["success"] for seed in ISSUE_SEEDS}
    bc = {c: success_rate(BC / f"eval_24k_s0_test_c{c}.json") for c in ("10", "4", "2")}
    issue = mean_std(final, ISSUE_SEEDS)
    validated = [seed for seed in ISSUE_SEEDS if "validation_successes" in final.get(seed, {})]
    rule = None
    if len(validated) == 3:
        total = sum(final[seed]["validation_successes"] for seed in ISSUE_SEEDS)
        preset_total = PRESET_VALIDATION["validation_totals"]["c4"]
        rule = {"validation_total": total, "preset_validation_total": preset_total, "adopt": total > preset_total}
    files = {(arm, seed): VAL150 / f"{arm}_s{seed}.json" for arm in ("warmup", "preset") for seed in ISSUE_SEEDS}
    rule_150 = None
    if all(path.exists() for path in files.values()):
        counts = {f"{arm} s{seed}": sum(successes(path).values()) for (arm, seed), path in files.items()}
        totals = {arm: sum(counts[f"{arm} s{seed}"] for seed in ISSUE_SEEDS) for arm in ("warmup", "preset")}
        rule_150 = {"episodes_per_model": 150, "reset_seeds": [1001, 1002, 1003], "successes": counts,
                    "totals": totals, "paired": {seed: paired(files["preset", seed], files["warmup", seed])
                                                 for seed in ISSUE_SEEDS},
                    "adopt": totals["warmup"] > totals["preset"],
                    "stage_seconds": stage_seconds(VAL150 / "wall.txt")}
    summary = {
        "env_id": "SquareAssembly-v0", "episodes": 150, "test_reset_seeds": [22, 32, 42], "validation_episodes": 60,
        "validation_reset_seed": 1000, "bc": "runs/s46/bc_24k_s0 (square_cpu_24k, seed 0; the preset's BC)",
        "change": "critic_warmup_steps 4096 (16 rollouts: value loss only), then the preset's 94 actor updates "
                  "(n_timesteps 28,096)",
        "bc_success": bc["10"], "bc_c4_success": bc["4"], "bc_c2_success": bc["2"],
        "final_success": {seed: row["success"] for seed, row in final.items()},
        "preset_final_success": preset, "models": final, "issue_seeds": issue,
        "preset_issue_seeds": mean_std({s: {"success": v} for s, v in preset.items()}, ISSUE_SEEDS),
        "welch_p_vs_preset": welch_p({s: final[s] for s in issue["seeds"]}, {s: PRESET_FIVE[s] for s in ISSUE_SEEDS}),
        # the second draw (second_draw.sh: 52 / 62) with the issue's seeds, against the preset's five models
        "all_seeds": mean_std(final, tuple(final)),
        "preset_all_seeds": mean_std(PRESET_FIVE, tuple(PRESET_FIVE)),
        "welch_p_all_seeds_vs_preset_five": welch_p(final, PRESET_FIVE),
        "issue_targets": {"bc_plus_25": bc["10"] + 0.25,
                          "every_seed_above_bc": all(row["success"] > bc["10"] for row in final.values()),
                          "mean_at_least_80": (issue["mean"] or 0) >= 0.80,
                          "mean_at_least_bc_plus_25": (issue["mean"] or 0) >= bc["10"] + 0.25},
        "rule": rule, "rule_validation_150": rule_150,
        "stage_seconds": stage_seconds(RUN / "wall.txt"),
        "command": "bash results/SquareAssembly-v0/critic_warmup/run.sh 22 42 & run.sh 32, then "
                   "second_draw.sh 52 62; validate150.sh warmup 22 32 42 & validate150.sh preset 22 32 42; "
                   "summary.py",
        "commit": args.commit, "machine": {"cpu_cores": 2, "gpu": None},
    }
    (OUT / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    for seed, row in final.items():
        print(f"seed {seed}: {row['success']:.1%} (preset {row['preset_same_seed']:.1%}), validation "
              f"{row.get('validation_successes')} / 60 (preset {row.get('validation_preset')})",
              {k: v for k, v in row.items() if k.startswith("vs_")})
    print("issue seeds", issue, "targets", summary["issue_targets"], "rule", rule)
    print("second rule (150 validation episodes per model)", rule_150)
    print("all seeds", summary["all_seeds"], "preset's five", summary["preset_all_seeds"], "Welch p",
          summary["welch_p_all_seeds_vs_preset_five"])


if __name__ == "__main__":
    main()
