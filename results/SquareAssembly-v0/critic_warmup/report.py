"""Session 55: the project's evaluation report (tables and force plots, as `pacact demo` writes them) of the BC, the
preset's final models without the warm-up and the warm-up's final models, from their test evaluations (no episode
rerun)::

    .venv/bin/python results/SquareAssembly-v0/critic_warmup/report.py   # -> report/ (report.md, results.json, plots)
"""

import json
from pathlib import Path

from pacact_sb3.evaluation.report import write_report
from pacact_sb3.evaluation.rollout import EvaluationResult

EVALUATIONS = {  # short names, so that the plots' labels do not overlap
    "BC c0=10": "runs/s46/eval_24k_s0_test_c10.json",  # the BC as LeRobot runs it
    "BC c=2": "runs/s46/eval_24k_s0_test_c2.json",  # the BC executing 2 actions per chunk, its best execution
    **{f"before s{seed}": f"runs/s46/rl_24k_s0/eval_final_s{seed}.json" for seed in (22, 32, 42)},  # no warm-up
    **{f"warm-up s{seed}": f"runs/s55/warmup/eval_final_s{seed}.json" for seed in (22, 32, 42)},
}


def main() -> None:
    results = [EvaluationResult.from_dict({**json.loads(Path(path).read_text()), "policy": name})
               for name, path in EVALUATIONS.items()]
    notes = ("SquareAssembly-v0, the 150 test episodes (50 x reset seeds 22 / 32 / 42), final models. The BC is "
             "square_cpu_24k with seed 0 (runs/s46/bc_24k_s0); 'before' is PAC-ACT with the zoo section before "
             "session 55, 'warm-up' the section with critic_warmup_steps 4096 (../README.md). Made by "
             "critic_warmup/report.py from the evaluations' files.")
    print(write_report(results, Path(__file__).parent / "report", notes=notes))


if __name__ == "__main__":
    main()
