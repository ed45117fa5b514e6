"""Fixed-seed figures that a pure refactor must leave identical (issue 16's acceptance test).

Runs, in the tree on ``PYTHONPATH``: a tiny ``pacact train`` (MetalTouch-Contour-v0, batched baseline penalty,
validation evaluation) from a tiny random ACT checkpoint, ``pacact eval`` of its final model and of the
checkpoint with the default test seeds and limit, one SquareAssembly-v0 evaluation (its default limit), and
``record_dataset`` of both env families; then prints every figure as JSON. Compare two trees::

    PYTHONPATH=/work/main:/work/main/envs OMP_NUM_THREADS=1 python benchmarks/refactor_check.py --out before.json
    PYTHONPATH=.:envs OMP_NUM_THREADS=1 python benchmarks/refactor_check.py --out after.json
    python benchmarks/refactor_check.py --compare before.json after.json

Takes ~10 minutes on one core.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

# c under its old name chunk_size (a DeprecationWarning since LeRobot's names, still c), so that trees from before
# and after that rename run the same file
YAML = """
MetalTouch-Contour-v0:
  n_envs: 2
  n_timesteps: 96
  policy: 'ACTPolicy'
  n_steps: 16
  batch_size: 16
  n_epochs: 2
  learning_rate: lin_1e-4
  clip_range: 0.2
  beta1: 3.0
  env_wrapper:
    - pacact_sb3.ChunkStepWrapper:
        chunk_size: 5
  env_kwargs:
    cameras: []
    environment_state: true
  policy_kwargs: "dict(log_std_init=-3.0, critic_lr_scale=5.0)"
"""


def _cli(*argv: str) -> None:
    from pacact_sb3.cli import main

    status = main(list(argv))
    if status:
        raise SystemExit(f"pacact {' '.join(argv)} exited {status}")


def _scalars(tb_dir: Path) -> dict[str, list[tuple[int, float]]]:
    """Every logged scalar (losses, KL, log σ, penalties, eval/*) by tag, as (step, value); timings excluded."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    (events,) = {p.parent for p in tb_dir.rglob("events.out.tfevents.*")}
    accumulator = EventAccumulator(str(events), size_guidance={"scalars": 0})
    accumulator.Reload()
    return {tag: [(e.step, e.value) for e in accumulator.Scalars(tag)]
            for tag in sorted(accumulator.Tags()["scalars"]) if not _is_timing(tag)}


def _is_timing(tag: str) -> bool:
    return tag.startswith("time/") or tag == "rollout/baseline_time_share"


def _eval_figures(out: Path) -> dict:
    """Every per-episode figure of ``results.json`` (latency and memory excluded: they are timings)."""
    results = json.loads((out / "results.json").read_text())
    return {name: {"per_episode": r["per_episode"],
                   **{k: v for k, v in r.items() if k != "per_episode" and not k.startswith(("latency", "peak"))}}
            for name, r in results.items()}


def _dataset_digest(root: Path) -> dict:
    """Recording summary figures and a digest of the recorded frames and task texts (videos excluded)."""
    digest = hashlib.sha256()
    for path in sorted([*(root / "data").rglob("*.parquet"), *(root / "meta").glob("tasks*.parquet")]):
        import pandas as pd

        digest.update(pd.read_parquet(path).to_csv().encode())
    info = json.loads((root / "meta" / "info.json").read_text())
    return {"data_sha256": digest.hexdigest(), "fps": info["fps"], "robot_type": info["robot_type"],
            "total_frames": info["total_frames"], "features": sorted(info["features"])}


def run(work: Path) -> dict:
    import numpy as np
    import torch

    torch.set_num_threads(1)
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from pacact_envs.recording import record_dataset
    from tiny_act import make_tiny_checkpoint

    figures: dict = {}
    ckpt = make_tiny_checkpoint(work / "act", cameras=(), environment_state=True)
    conf = work / "tiny.yml"
    conf.write_text(YAML)
    _cli("train", "--env", "MetalTouch-Contour-v0", "-conf", str(conf), "--pretrained", str(ckpt), "-f",
         str(work / "logs"), "--seed", "3", "--save-freq", "0", "--eval-freq", "48", "--eval-episodes", "2",
         "--no-progress")
    run_dir = work / "logs" / "pac_ppo" / "MetalTouch-Contour-v0_s3"
    figures["train_scalars"] = _scalars(run_dir / "tb")
    figures["train_evaluations"] = np.load(run_dir / "eval" / "evaluations.npz")["history"].tolist()
    _cli("eval", "--env", "MetalTouch-Contour-v0", "--compare", str(ckpt), str(run_dir / "final_model.zip"),
         "--episodes", "1", "--out", str(work / "eval"))
    figures["eval_metal_touch"] = _eval_figures(work / "eval")

    square = make_tiny_checkpoint(work / "square_act", cameras=(), environment_state=True, state_dim=9, env_dim=7,
                                  action_dim=7)
    _cli("eval", "--env", "SquareAssembly-v0", "--policy", str(square), "--episodes", "1", "--seeds", "5",
         "--out", str(work / "eval_square"))
    figures["eval_square"] = _eval_figures(work / "eval_square")
    figures["report_square"] = (work / "eval_square" / "report.md").read_text().split("## Online")[0]

    for env_id, cameras in (("MetalTouch-Contour-v0", ("front",)), ("SquareAssembly-v0", ())):
        summary = record_dataset(env_id, 1, work / f"ds_{env_id}", image_size=32, environment_state=True,
                                 cameras=cameras)
        figures[f"record_{env_id}"] = {"seeds": summary.seeds, "attempts": summary.attempts,
                                       "frames": summary.frames, **_dataset_digest(summary.root)}
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, help="write the figures here (JSON)")
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("BEFORE", "AFTER"))
    args = parser.parse_args()
    if args.compare:
        before, after = (json.loads(p.read_text()) for p in args.compare)
        for figures in (before, after):  # timings (not figures) in files written before they were left out
            figures["train_scalars"] = {k: v for k, v in figures["train_scalars"].items() if not _is_timing(k)}
        differ = [key for key in sorted({*before, *after}) if before.get(key) != after.get(key)]
        print("identical" if not differ else f"differ: {differ}")
        raise SystemExit(1 if differ else 0)
    with tempfile.TemporaryDirectory() as work:
        figures = run(Path(work))
    text = json.dumps(figures, indent=1, sort_keys=True)
    if args.out:
        args.out.write_text(text)
    print(json.dumps({k: figures[k] for k in ("eval_metal_touch", "eval_square")}, indent=1)[:4000])


if __name__ == "__main__":
    main()
