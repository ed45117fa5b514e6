"""Leads 2, 3 and 5 of the convergence diagnosis, read from training runs' tensorboard logs: how well the
critic explains the returns, how far the policy mean moves from BC (d = ‖μ_θ − μ_base‖² per chunk, in rad² and
in the checkpoint's normalised action units), and how hard the trust region binds (clip fraction, KL).

Prints, per run, each quantity averaged over the first, middle and last third of the run. Example (README,
"Why post-training did not converge")::

    .venv/bin/python benchmarks/run_dynamics.py runs/ab/A runs/ab/C --json results/diagnosis/dynamics.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

SCALARS = {
    "train/explained_variance": "explained var",
    "train/clip_fraction": "clip fraction",
    "train/kl": "KL per chunk",
    "train/kl_penalty": "β1 · KL (loss)",
    "train/policy_gradient_loss": "policy-gradient loss",
    "rollout/baseline_d_env": "d (rad²)",
    "rollout/baseline_d_normalized": "d (normalised)",
    "rollout/success_rate": "rollout success",
}


def thirds(values: np.ndarray) -> list[float]:
    return [float(part.mean()) for part in np.array_split(values, 3)] if len(values) >= 3 else [float("nan")] * 3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+", help="pacact train log folders (searched for tb/ event files)")
    parser.add_argument("--json")
    args = parser.parse_args()
    table = {}
    print(f"{'run':>34} | " + " | ".join(f"{label:>22}" for label in SCALARS.values()))
    print(f"{'':>34} | " + " | ".join(f"{'first / middle / last':>22}" for _ in SCALARS))
    for folder in map(Path, args.folders):
        for tb in sorted(folder.glob("**/tb/*")):
            events = EventAccumulator(str(tb))
            events.Reload()
            tags = events.Tags()["scalars"]
            run = f"{folder.name}/{tb.parent.parent.name}"
            table[run] = {key: thirds(np.array([e.value for e in events.Scalars(key)])) if key in tags else None
                          for key in SCALARS}
            cells = ["-" if v is None else " / ".join(f"{x:.2g}" for x in v) for v in table[run].values()]
            print(f"{run:>34} | " + " | ".join(f"{c:>22}" for c in cells))
    if args.json:
        Path(args.json).write_text(json.dumps(table, indent=2))


if __name__ == "__main__":
    main()
