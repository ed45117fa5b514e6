"""Builds correlated_noise_contour.json (issue 11, lead 7) from the cached evaluations of the runs below.

Run from the repository root after the commands listed in the JSON's "commands" (each writes the file read here)::

    python results/diagnosis/make_correlated_noise.py
"""

import json
import subprocess
from pathlib import Path

import numpy as np

RUNS, DITHER = Path("runs/ab"), Path("runs/dither")


def _rows(path: Path) -> dict:
    return json.loads(path.read_text())["settings"]


def _sampled(label: str) -> dict:
    """Deterministic vs sampled success of one noise_gap evaluation (50 validation episodes)."""
    rows = json.loads((DITHER / f"{label}.json").read_text())["rows"]
    return {row["setting"]: {"success": row["success"], "stalls": row["fail_stall"], "wanders": row["fail_wander"]}
            for row in rows}


def _curve(folder: Path, seed: int) -> list[float]:
    history = np.load(folder / "pac_ppo" / f"MetalTouch-Contour-v0_s{seed}" / "eval" / "evaluations.npz")["history"]
    return [round(float(s), 2) for s in history[:, 1]]


def main() -> None:
    ab = _rows(RUNS / "F" / "compare_C_F.json")
    for longer in (RUNS / "C24" / "compare_C24.json", RUNS / "F24" / "compare_F24.json"):  # resumed to 2.4e4 chunks
        ab.update(_rows(longer))
    table = {name: {seed: v["final_test"] for seed, v in seeds.items()} for name, seeds in ab.items()}
    windows = {name: {seed: v["final_window_validation"] for seed, v in seeds.items()} for name, seeds in ab.items()}
    summary = {name: {"mean": float(np.mean(list(v.values()))), "std": float(np.std(list(v.values())))}
               for name, v in table.items()}
    out = {
        "issue": 11,
        "env_id": "MetalTouch-Contour-v0",
        "episodes": 150,
        "bc_success": json.loads((RUNS / "F" / "compare_C_F.json").read_text())["bc_success"],
        "what": "Where the stochastic policy's success comes from, and one change against its absence: noise "
                "correlated along the chunk (AR(1), rho 0.9, ACTActorCriticPolicy(noise_correlation=0.9)) in "
                "training, everything else the cpu preset C (normalised log sigma -2.5), seeds 22/32/42.",
        "mechanism": {
            "note": "50 validation episodes (seed 1000), benchmarks/eval_noise_gap.py. ctrl = the E runs continued "
                    "6,000 chunks at log sigma -2.0 (trained with independent noise), sampled at their training "
                    "sigma with independent (rho 0) or correlated (rho 0.9) noise of the same per-step size; "
                    "F = trained with rho 0.9, sampled at its training noise.",
            **{f"ctrl s{s}, rho {r}": _sampled(f"ctrl{s}_rho{r}") for s in (22, 32, 42) for r in ("0.0", "0.9")},
            **{f"F s{s}, rho 0.9": _sampled(f"F{s}_rho0.9") for s in (22, 32, 42)},
        },
        "final_test_success": table,
        "final_test_summary": summary,
        "final_window_validation": windows,
        "validation_curves": {name: {s: _curve(RUNS / name, s) for s in (22, 32, 42)}
                              for name in ("C", "F", "C24", "F24")},
        "commands": [
            "pacact train --algo pac_ppo --env MetalTouch-Contour-v0 -conf zoo_configs/pac_ppo_cpu.yml --pretrained "
            "runs/bc/Contour/act -f runs/ab/F --seed S --eval-freq 1000 --eval-episodes 50 --save-freq 2000 "
            "-params \"policy_kwargs:dict(log_std_init=-2.5, noise_space='normalized', critic_lr_scale=10.0, "
            "noise_correlation=0.9)\" (S = 22, 32, 42, three at once; C: the same without noise_correlation)",
            "F24: runs/ab/F copied to runs/ab/F24, then the same command with -n 24000 (resumes at 12,032 chunks); "
            "C24 likewise from runs/ab/C (its config.yml's env_wrapper key renamed chunk_size -> n_action_steps, "
            "the same c), with -params \"policy_kwargs:dict(log_std_init=-2.5, noise_space='normalized', "
            "critic_lr_scale=10.0)\"",
            "benchmarks/compare_runs.py --env MetalTouch-Contour-v0 --bc runs/bc/Contour/act --runs runs/ab/C "
            "runs/ab/F --workers 2 --out runs/ab/F/compare_C_F.json (and --runs runs/ab/C24 --out "
            "runs/ab/C24/compare_C24.json, --runs runs/ab/F24 --out runs/ab/F24/compare_F24.json)",
            "benchmarks/eval_noise_gap.py --policies ctrlS=runs/anneal_ctrl/runs/pac_ppo/MetalTouch-Contour-v0_sS/"
            "final_model.zip --log-std -2.0 --correlation 0.0|0.9 --json runs/dither/ctrlS_rhoR.json",
            "benchmarks/eval_noise_gap.py --policies FS=runs/ab/F/pac_ppo/MetalTouch-Contour-v0_sS/final_model.zip "
            "--log-std -2.5 --correlation 0.9 --json runs/dither/FS_rho0.9.json",
        ],
        "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                 text=True).stdout.strip(),
        "wall_s": {"F, 3 seeds at once (training)": 1010, "F24 continuation (training)": 1552,
                   "C24 continuation (training)": 1354,
                   "note": "2 cores shared with 4-9 other processes, one torch thread each"},
    }
    Path("results/diagnosis/correlated_noise_contour.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
