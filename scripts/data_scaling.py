"""Paper's data-scaling figure: BC success against the number of demonstrations (cpu preset).

Each dataset size goes through collect -> pretrain -> eval, and every stage is skipped when its output
exists, so the script resumes where it stopped (an interrupted pretrain continues from its last training
checkpoint). It takes hours on 2 cores; run it in the background:

    nohup .venv/bin/python scripts/data_scaling.py --env MetalTouch-Contour-v0 --out runs/scaling &
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pacact_envs  # noqa: F401  (registers the env ids)
from pacact_envs.recording import record_dataset

from pacact_sb3.evaluation.rollout import evaluate
from pacact_sb3.evaluation.runners import LeRobotACTRunner
from pacact_sb3.pretrain import get_preset, pretrain


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="MetalTouch-Contour-v0")
    parser.add_argument("--sizes", type=int, nargs="+", default=[50, 100, 200, 400, 800])
    parser.add_argument("--preset", default="cpu")
    parser.add_argument("--episodes", type=int, default=50, help="evaluation episodes per seed")
    parser.add_argument("--seeds", type=int, nargs="+", default=[22])
    parser.add_argument("--out", default="runs/scaling")
    args = parser.parse_args()

    preset = get_preset(args.preset)
    out = Path(args.out)
    points = {}
    for size in args.sizes:
        run = out / f"{size}_episodes"
        dataset, checkpoint, result_file = run / "dataset", run / "act", run / "eval.json"
        if not dataset.exists():
            record_dataset(args.env, size, dataset, environment_state=preset.environment_state,
                           cameras=None if preset.images else ())
        if not checkpoint.exists():
            pretrain(dataset, checkpoint, preset=args.preset, resume=True, log_dir=run / "tb")
        if not result_file.exists():
            result = evaluate(LeRobotACTRunner(checkpoint, name=f"ACT-{size}"), args.env, args.seeds, args.episodes)
            result_file.write_text(json.dumps(result.summary(), indent=2))
        points[size] = json.loads(result_file.read_text())["success_rate"]
        print(f"{size:4d} demonstrations: BC success {points[size]:.1%}")
    plot(points, out / "data_scaling.png", args.env)


def plot(points: dict[int, float], path: Path, env_id: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    sizes = sorted(points)
    ax.plot(sizes, [100 * points[s] for s in sizes], "o-")
    ax.set(xscale="log", xlabel="demonstrations", ylabel="BC success (%)", ylim=(0, 105), title=env_id)
    ax.set_xticks(sizes, [str(s) for s in sizes])
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"plot: {path}")


if __name__ == "__main__":
    main()
