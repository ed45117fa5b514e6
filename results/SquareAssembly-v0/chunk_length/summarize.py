"""Writes summary.json of results/SquareAssembly-v0/chunk_length from session 32's evaluation files (runs/s32) and
session 31's BC and c = 8 runs it compares with (runs/s31).

    .venv/bin/python results/SquareAssembly-v0/chunk_length/summarize.py
"""

import json
import re
import statistics
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, "benchmarks")
from paired_success import paired, success_rate  # noqa: E402

S31, S32, RL, LONGER = Path("runs/s31"), Path("runs/s32"), Path("runs/s32/c2"), Path("runs/s32/c2_longer")
BC6K_RL = Path("runs/s32/c2_bc6k")
OUT = Path(__file__).parent / "summary.json"
BC_C10 = S31 / "eval_bc600_12k.json"
VALIDATION = {"10 (the checkpoint's, c0)": S31 / "val_bc600_12k",
              **{str(c): S32 / f"c_sweep/val_c{c}" for c in (8, 4, 2, 1)},
              "1, temporal ensembling 0.01": S32 / "c_sweep/val_te"}
BCS_6K = {"6000 steps, seed 0 (runs/s30/bc600)": (Path("runs/s30/eval_bc600.json"), S32 / "eval_bc600_6k_s0_c2.json"),
          "6000 steps, seed 1 (runs/s31/bc600_s1)": (S31 / "eval_bc600_s1.json", S32 / "eval_bc600_6k_s1_c2.json")}


def validation(folder: Path) -> dict:
    (result,) = json.loads((folder / "results.json").read_text()).values()
    keys = ("success_rate", "completion_steps", "share_episodes_over_60N", "force_safe_success_rate")
    return {key: result[key] for key in keys}


def walls(path: Path) -> dict[str, int]:
    return {k: int(v) for k, v in re.findall(r"^WALL (\S+) (\d+) s$", path.read_text(), re.M)}


bc_tests = {c: S32 / f"eval_bc_c{c}.json" for c in (2, 4) if (S32 / f"eval_bc_c{c}.json").exists()}
seeds = [s for s in ("22", "32", "42") if (RL / f"eval_s{s}.json").exists()]
finals = {s: success_rate(RL / f"eval_s{s}.json") for s in seeds}
summary = {
    "command": "csweep.sh, bc_test.sh c2 c4, rl_c2.sh 22 | 32 | 42, bc_c2_6k.sh, longer_c2.sh 22 | 32, "
               "rl_c2_bc6k.sh 22 | 32 (this folder), then this script",
    "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip(),
    "env_id": "SquareAssembly-v0",
    "bc": "runs/s31/bc600_12k (600 demonstrations, square_cpu with 12,000 steps and the cosine over 12,000)",
    "bc_validation_by_n_action_steps": {c: validation(folder) for c, folder in VALIDATION.items()},
    "bc_validation_paired_vs_10": {c: paired(VALIDATION["10 (the checkpoint's, c0)"] / "results.json",
                                            folder / "results.json") for c, folder in list(VALIDATION.items())[1:]},
    "episodes": 150,
    "test_reset_seeds": [22, 32, 42],
    "bc_test_by_n_action_steps": {"10": success_rate(BC_C10), **{str(c): success_rate(p) for c, p in bc_tests.items()}},
    "bc_test_paired_vs_10": {str(c): paired(BC_C10, p) for c, p in bc_tests.items()},
    "bc_success": success_rate(BC_C10),
    "bc_success_at_c_2": success_rate(S32 / "eval_bc_c2.json"),
    "n_action_steps": 2,
    "chunks_per_seed": 24000,
    "final_success": finals,
    "final_success_mean_std": ({"mean": statistics.fmean(finals.values()), "std": statistics.pstdev(finals.values())}
                               if finals else {}),
    "vs_bc_at_c_2": {s: paired(S32 / "eval_bc_c2.json", RL / f"eval_s{s}.json") for s in seeds},
    "vs_bc": {s: paired(BC_C10, RL / f"eval_s{s}.json") for s in seeds},
    "vs_pac_act_at_c_8": {s: paired(S31 / f"bc12k/eval_s{s}.json", RL / f"eval_s{s}.json") for s in seeds},
    "bc_6000_steps_at_c_2": {name: {"c0_10": success_rate(c10), "c_2": success_rate(c2), "paired": paired(c10, c2)}
                             for name, (c10, c2) in BCS_6K.items() if c2.exists()},
    "longer_4.8e4_chunks": {s: {"final_success": success_rate(LONGER / f"eval_s{s}.json"),
                                "vs_2.4e4": paired(RL / f"eval_s{s}.json", LONGER / f"eval_s{s}.json")}
                            for s in seeds if (LONGER / f"eval_s{s}.json").exists()},
    "from_the_6000_step_bc_seed_0": {
        s: {"final_success": success_rate(BC6K_RL / f"eval_s{s}.json"),
            "vs_bc_at_c_2": paired(S32 / "eval_bc600_6k_s0_c2.json", BC6K_RL / f"eval_s{s}.json"),
            "vs_pac_act_at_c_8": paired(Path(f"runs/s30/eval_s{s}.json"), BC6K_RL / f"eval_s{s}.json")}
        for s in ("22", "32", "42") if (BC6K_RL / f"eval_s{s}.json").exists()},
    "wall_seconds": {**walls(S32 / "timings.txt"),
                     **(walls(RL / "timings.txt") if (RL / "timings.txt").exists() else {}),
                     **(walls(LONGER / "timings.txt") if (LONGER / "timings.txt").exists() else {}),
                     **{f"bc6k_{k}": v for k, v in walls(BC6K_RL / "timings.txt").items()}},
}
OUT.write_text(json.dumps(summary, indent=2) + "\n")
print(json.dumps(summary, indent=2))
