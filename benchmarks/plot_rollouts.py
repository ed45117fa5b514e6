"""The stochastic training rollouts' success (SB3's mean over the last 100 episodes) against chunk steps, for
PAC-ACT runs of ``pacact train`` log folders, one colour per ``--run`` and one line style per training seed.

``--run LABEL=LOGS[,LOGS...]``: a continued run's copy of its folder comes after the first (its log holds a copy
of the first part's, so the points are keyed by chunk step). ``--control-steps`` puts control steps on the x axis
(chunk steps × each run's c, read from its ``config.yml``), for runs of different c. Example
(results/SquareAssembly-v0/n_envs_16/)::

    .venv/bin/python benchmarks/plot_rollouts.py --env SquareAssembly-v0 \\
        --run "4 envs (control)=runs/s30/logs,runs/s30/longer/logs" --run "16 envs=runs/s31/logs" \\
        --seeds 22 32 --out results/SquareAssembly-v0/n_envs_16/rollouts.png
"""

import argparse
from pathlib import Path

import matplotlib
import yaml

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from pacact_sb3.reproduce.experiments import n_action_steps
from pacact_sb3.reproduce.trajectory import rollout_success

COLORS = ("tab:gray", "tab:blue", "tab:orange", "tab:green")
STYLES = ("-", "--", ":", "-.")


def executed_actions(run_dir: Path) -> int:
    """c of a run: its ChunkStepWrapper's ``n_action_steps`` in the ``config.yml`` that ``pacact train`` saved."""
    wrappers = yaml.safe_load((run_dir / "config.yml").read_text())["hyperparams"]["env_wrapper"]
    return n_action_steps([(name, kwargs or {}) for wrapper in wrappers for name, kwargs in wrapper.items()])


def curve(run_dirs: list[str], env_id: str, seed: int, control_steps: bool) -> tuple[list[float], list[float]]:
    points: dict[float, float] = {}
    for logs in run_dirs:
        run_dir = Path(f"{logs}/pac_ppo/{env_id}_s{seed}")
        if run_dir.is_dir():
            c = executed_actions(run_dir) if control_steps else 1
            points.update({step * c: value for step, value in rollout_success(run_dir)})
    steps = sorted(points)
    return steps, [points[s] for s in steps]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", required=True)
    parser.add_argument("--run", action="append", required=True, help="LABEL=LOGS[,LOGS...]")
    parser.add_argument("--seeds", type=int, nargs="+", default=[22, 32, 42])
    parser.add_argument("--out", required=True)
    parser.add_argument("--control-steps", action="store_true", help="x axis in control steps (chunk steps x c)")
    args = parser.parse_args()
    if len(args.run) > len(COLORS) or len(args.seeds) > len(STYLES):
        parser.error(f"at most {len(COLORS)} runs and {len(STYLES)} seeds")

    fig, ax = plt.subplots(figsize=(7, 4))
    for spec, color in zip(args.run, COLORS, strict=False):
        label, sep, dirs = spec.partition("=")
        if not sep:
            parser.error(f"--run {spec!r}: expected LABEL=LOGS[,LOGS...]")
        for seed, style in zip(args.seeds, STYLES, strict=False):
            steps, values = curve(dirs.split(","), args.env, seed, args.control_steps)
            if steps:
                ax.plot(steps, values, style, color=color, label=f"{label}, seed {seed}")
    ax.set_xlabel("control steps" if args.control_steps else "chunk steps")
    ax.set_ylabel("training rollout success (last 100 episodes)")
    ax.set_title(f"{args.env}: PAC-ACT's stochastic rollouts")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(args.out)


if __name__ == "__main__":
    main()
