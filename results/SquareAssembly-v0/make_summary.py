"""Square Assembly results from cached test evaluations: summary.json, report.md (completion and force tables),
learning_curve.png, made with the project's own code (``pacact_sb3.evaluation.report``'s tables and curve plot).

The inputs are the test evaluations of the BC checkpoint and of every seed's ``final_model.zip`` on the 150 test
episodes (50 x seeds 22/32/42, deterministic, limit 500), as ``benchmarks/compare_runs.py`` caches them
(``EvaluationResult.to_dict()``: ``BC_test.json`` beside the checkpoint, ``test_final.json`` in each run folder).
The runs were trained without validation evaluations (``--eval-freq 0``: the budget), so the learning curve is the
training rollouts' success rate (stochastic chunks; SB3's mean over the last <= 100 finished episodes, logged
after every rollout of 4 envs x 64 chunks), as the paper's Square figure shows rollout success. Then::

    PYTHONPATH=.:envs .venv/bin/python results/SquareAssembly-v0/make_summary.py --bc BC --runs RUNS \\
        --notes notes.json --report-notes notes.md --out results/SquareAssembly-v0
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from pacact_envs import SQUARE_ASSEMBLY_ID

from pacact_sb3.demo import FINAL_WINDOW, final_window
from pacact_sb3.evaluation.report import plot_learning_curves, provenance, write_report
from pacact_sb3.evaluation.rollout import EvaluationResult

ENV_ID = SQUARE_ASSEMBLY_ID


def rollout_history(run: Path) -> np.ndarray:
    """Rows (chunk step, rollout success rate) from the run's tensorboard log."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    rows = []
    for folder in sorted((run / "tb").glob("PACPPO_*")):
        events = EventAccumulator(str(folder))
        events.Reload()
        if "rollout/success_rate" in events.Tags()["scalars"]:
            rows += [(e.step, e.value) for e in events.Scalars("rollout/success_rate")]
    steps = {}
    for step, value in rows:
        steps[step] = value  # a resumed run logs its last step again: keep the newest
    return np.array(sorted(steps.items()), dtype=float)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bc", required=True, help="the BC checkpoint (its _test.json cache is read)")
    parser.add_argument("--runs", required=True, help="the pacact train log folder of the three seeds")
    parser.add_argument("--notes", help="JSON of extra keys for summary.json (commands, wall times)")
    parser.add_argument("--report-notes", help="markdown put at the top of report.md (commands, wall times)")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()

    bc_path = Path(args.bc)
    bc = EvaluationResult.from_dict(json.loads(bc_path.with_name(bc_path.name + "_test.json").read_text()))
    bc.policy = "bc"
    runs = sorted((Path(args.runs) / "pac_ppo").glob(f"{ENV_ID}_s*"), key=lambda p: int(p.name.rsplit("_s", 1)[1]))
    finals, histories = {}, {}
    for run in runs:
        seed = int(run.name.rsplit("_s", 1)[1])
        result = EvaluationResult.from_dict(json.loads((run / "test_final.json").read_text()))
        result.policy = f"pacact_s{seed}"
        finals[seed] = result
        histories[seed] = rollout_history(run)

    def success(result: EvaluationResult) -> float:
        return float(np.mean([e.success for e in result.episodes]))

    final = {seed: success(r) for seed, r in finals.items()}
    window = {seed: final_window(h) for seed, h in histories.items()}
    bc_success = success(bc)
    summary = {
        "env_id": ENV_ID,
        "episodes": len(bc.episodes),
        "test_seeds": sorted({e.seed // 10_000 for e in bc.episodes}),
        "bc_success": bc_success,
        "final_success": final,
        "final_success_mean": float(np.mean(list(final.values()))),
        "final_success_std": float(np.std(list(final.values()))),
        "seeds_above_bc": int(sum(v > bc_success for v in final.values())),
        "rollout_final_window": {"share": FINAL_WINDOW, "per_seed": window,
                                 "mean": float(np.mean(list(window.values()))),
                                 "std": float(np.std(list(window.values())))},
        "rollout_success_curves": {seed: h.tolist() for seed, h in histories.items()},
    }
    if args.notes:
        summary.update(json.loads(Path(args.notes).read_text()))
    summary["provenance"] = provenance()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    plot_learning_curves(histories, bc_success, out / "learning_curve.png", threshold=0.8,
                         title=f"{ENV_ID}: PAC-ACT training rollouts (BC: its test success)",
                         ylabel="rollout success, last <= 100 episodes (%)")
    notes = Path(args.report_notes).read_text() if args.report_notes else ""
    write_report([bc, *finals.values()], out, notes=notes)
    (out / "results.json").unlink(missing_ok=True)  # per-episode rows: large, and in the run folders
    print(json.dumps({k: summary[k] for k in ("bc_success", "final_success", "final_success_mean",
                                              "final_success_std", "seeds_above_bc")}, indent=2))


if __name__ == "__main__":
    main()
