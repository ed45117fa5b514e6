"""The ``pacact`` command line: one subcommand per step of the pipeline."""

from __future__ import annotations

import argparse
import sys


def _collect(args: argparse.Namespace) -> int:
    from pacact_envs.recording import record_dataset

    summary = record_dataset(
        env_id=args.env,
        episodes=args.episodes,
        root=args.root,
        repo_id=args.repo_id,
        seed=args.seed,
        variability=args.variability,
        image_size=args.image_size,
        environment_state=args.environment_state,
        overwrite=args.overwrite,
    )
    print(summary)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pacact", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    collect = sub.add_parser(
        "collect",
        help="record scripted-expert demonstrations as a LeRobotDataset (v3)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example:\n  pacact collect --env MetalTouch-Contour-v0 --episodes 50 --root runs/contour/dataset",
    )
    collect.add_argument("--env", required=True, help="gymnasium id, e.g. MetalTouch-Contour-v0")
    collect.add_argument("--episodes", type=int, required=True, help="successful episodes to keep")
    collect.add_argument("--root", required=True, help="dataset folder to create")
    collect.add_argument("--repo-id", default=None, help="LeRobot repo_id (default: local/<env id>)")
    collect.add_argument("--seed", type=int, default=0, help="first reset seed; episode i uses seed + i")
    collect.add_argument("--variability", type=float, default=1.0, help="expert variability (0 = nominal)")
    collect.add_argument("--image-size", type=int, default=96, help="camera resolution (paper: 512)")
    collect.add_argument("--environment-state", action="store_true", help="also record the part's position")
    collect.add_argument("--overwrite", action="store_true", help="replace an existing dataset at --root")
    collect.set_defaults(func=_collect)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
