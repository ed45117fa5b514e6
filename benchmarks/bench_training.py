"""PAC-ACT training throughput at the cpu preset: where one iteration's time goes, and today's code against an
older commit, side by side.

One iteration = one rollout (n_envs × n_steps chunk decisions: env physics, actor + critic forward, the frozen
baseline's forward for Eq. (9)) and one update (n_epochs passes of minibatches: forward, backward, optimizer).
The profile times each part by wrapping it (env ``step_wait``, the actor / critic / baseline forwards, autograd's
backward, the optimizer's step); what is left is SB3's own bookkeeping (buffer, GAE, logging).

``--compare-with REV`` runs the same measurement with the library code of ``REV`` (a temporary git worktree, the
same script, the same seed), alternating the two in fresh processes so machine load hits both alike, and prints
chunk decisions per second of each, their ratio, and the first iterations' losses (same seed: the learning curve
should agree to float rounding)::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_training.py --checkpoint runs/bc/Contour/act \\
        --compare-with 58a2424 --vec-env dummy subproc --repeats 2 --out results/speed/training.json
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch

REPO = Path(__file__).resolve().parents[1]
ENV_ID = "MetalTouch-Contour-v0"


class Timers:
    """Seconds per labelled part; ``phase`` ("rollout" / "update") prefixes the network parts."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self.phase = "rollout"

    def wrap(self, obj, name: str, label: str, phased: bool = False) -> None:
        original = getattr(obj, name)

        def timed(*args, **kwargs):
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                self.seconds[f"{self.phase}: {label}" if phased else label] += time.perf_counter() - start

        setattr(obj, name, timed)


def measure(checkpoint: str, iterations: int, seed: int, vec_env: str = "dummy") -> dict:
    """Train ``iterations`` iterations of the cpu preset from ``checkpoint``; return timings and losses."""
    from bench_core import peak_rss_mb
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    import pacact_sb3
    from pacact_sb3 import PACPPO
    from pacact_sb3.zoo import build_run

    torch.set_num_threads(1)
    run = build_run(REPO / "zoo_configs" / "pac_ppo_cpu.yml", ENV_ID, algo_cls=PACPPO)
    env = make_vec_env(ENV_ID, n_envs=run.n_envs, seed=seed, env_kwargs=run.env_kwargs, wrapper_class=run.env_wrapper,
                       vec_env_cls={"dummy": DummyVecEnv, "subproc": SubprocVecEnv}[vec_env])
    model = PACPPO(run.policy, env, seed=seed, policy_kwargs={**run.policy_kwargs, "pretrained_path": checkpoint},
                   **run.algo_kwargs)
    log_dir = tempfile.mkdtemp()
    model.set_logger(configure(log_dir, ["csv"]))
    model.baseline_actor = model._make_baseline()

    timers = Timers()
    timers.wrap(env, "step_wait", "rollout: env physics")
    timers.wrap(model.policy.actor, "forward", "actor forward", phased=True)
    timers.wrap(model.policy.critic, "forward", "critic forward", phased=True)
    timers.wrap(model.baseline_actor, "forward", "rollout: baseline forward (Eq. 9)")
    timers.wrap(model.policy.optimizer, "step", "update: optimizer step")
    backward = torch.Tensor.backward

    def timed_backward(tensor, *args, **kwargs):
        start = time.perf_counter()
        backward(tensor, *args, **kwargs)
        timers.seconds["update: backward"] += time.perf_counter() - start

    torch.Tensor.backward = timed_backward
    for name, phase in (("collect_rollouts", "rollout"), ("train", "update")):
        original = getattr(model, name)

        def phased(*args, _original=original, _phase=phase, **kwargs):
            timers.phase = _phase
            start = time.perf_counter()
            try:
                return _original(*args, **kwargs)
            finally:
                timers.seconds[f"{_phase} total"] += time.perf_counter() - start

        setattr(model, name, phased)

    chunks = iterations * run.n_envs * model.n_steps
    start = time.perf_counter()
    model.learn(chunks, progress_bar=False)
    wall = time.perf_counter() - start
    torch.Tensor.backward = backward
    env.close()
    import csv

    with open(Path(log_dir) / "progress.csv") as handle:
        rows = list(csv.DictReader(handle))
    keys = ("train/value_loss", "train/policy_gradient_loss", "train/approx_kl", "rollout/env_reward")
    return {"library": str(Path(pacact_sb3.__file__).parent), "chunks": chunks, "wall_s": wall,
            "chunks_per_s": chunks / wall, "seconds": dict(timers.seconds),
            "peak_rss_mb": peak_rss_mb(),
            "losses": [{k: float(row[k]) for k in keys if row.get(k)} for row in rows]}


def in_subprocess(library: Path, args, vec_env: str) -> dict:
    """:func:`measure` in a fresh interpreter that imports the package from ``library``."""
    env = {**os.environ, "PYTHONPATH": f"{library}:{library / 'envs'}", "OMP_NUM_THREADS": "1"}
    command = [sys.executable, __file__, "--checkpoint", str(Path(args.checkpoint).absolute()), "--iterations",
               str(args.iterations), "--seed", str(args.seed), "--vec-env", vec_env, "--json"]
    done = subprocess.run(command, capture_output=True, text=True, env=env, cwd=library, check=False)
    if done.returncode:
        raise RuntimeError(f"measurement with {library} failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def print_profile(result: dict) -> None:
    seconds, total = result["seconds"], result["wall_s"]
    parts = ["rollout: env physics", "rollout: actor forward", "rollout: critic forward",
             "rollout: baseline forward (Eq. 9)", "update: actor forward", "update: critic forward", "update: backward",
             "update: optimizer step"]
    rollout_other = seconds.get("rollout total", 0) - sum(seconds.get(p, 0) for p in parts if p.startswith("rollout"))
    update_other = seconds.get("update total", 0) - sum(seconds.get(p, 0) for p in parts if p.startswith("update"))
    print(f"   {result['chunks']} chunk decisions in {total:.1f} s = {result['chunks_per_s']:.1f} chunks/s, "
          f"peak RSS {result['peak_rss_mb']:.0f} MB ({result['library']})")
    for part in [*parts[:4], "rollout: other (SB3 buffer, GAE, callbacks)", *parts[4:], "update: other (SB3)"]:
        value = rollout_other if part.startswith("rollout: other") else update_other if "other" in part else \
            seconds.get(part, 0.0)
        print(f"     {part:<46} {value:7.2f} s {100 * value / total:5.1f}%")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--checkpoint", required=True, help="a cpu-preset BC checkpoint (pacact pretrain --preset cpu)")
    parser.add_argument("--iterations", type=int, default=2, help="rollout + update iterations per measurement")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--compare-with", default=None, metavar="REV", help="also measure this git revision")
    parser.add_argument("--repeats", type=int, default=1, help="alternating measurements per revision")
    parser.add_argument("--vec-env", nargs="+", default=["dummy"], choices=("dummy", "subproc"),
                        help="env stepping of the current code's runs (the older revision: dummy, as it had)")
    parser.add_argument("--out", default=None, help="write the figures as JSON here")
    parser.add_argument("--json", action="store_true", help=argparse.SUPPRESS)  # internal: one measurement
    args = parser.parse_args()
    if args.json:
        print(json.dumps(measure(args.checkpoint, args.iterations, args.seed, args.vec_env[0])))
        return

    report = {"checkpoint": args.checkpoint, "iterations": args.iterations, "seed": args.seed, "runs": {}}
    with tempfile.TemporaryDirectory() as tmp:
        setups = {f"current ({v})" if len(args.vec_env) > 1 else "current": (REPO, v) for v in args.vec_env}
        if args.compare_with:
            old = Path(tmp) / "old"
            subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(old), args.compare_with],
                           check=True, capture_output=True)
            setups[args.compare_with] = (old, "dummy")
        try:
            for _ in range(args.repeats):
                for name, (library, vec_env) in setups.items():
                    report["runs"].setdefault(name, []).append(in_subprocess(library, args, vec_env))
        finally:
            if args.compare_with:
                subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(old)], check=False)
    for name, runs in report["runs"].items():
        print(f"\n{name}:")
        for result in runs:
            print_profile(result)
    if args.compare_with:
        old = np.mean([r["chunks_per_s"] for r in report["runs"][args.compare_with]])
        report["speedup"] = {}
        for name in report["runs"]:
            if name != args.compare_with:
                current = np.mean([r["chunks_per_s"] for r in report["runs"][name]])
                report["speedup"][name] = current / old
                print(f"\nchunks/s: {name} {current:.1f}, {args.compare_with} {old:.1f}: {current / old:.2f}x")
        first = next(iter(report["runs"]))
        print(f"first iterations ({first} | {args.compare_with}):")
        for new, was in zip(report["runs"][first][0]["losses"], report["runs"][args.compare_with][0]["losses"],
                            strict=False):
            print("   " + "  ".join(f"{k.split('/')[1]} {new.get(k, float('nan')):.5g} | {was.get(k, float('nan')):.5g}"
                                    for k in new))
    if args.out:
        sys.path.insert(0, str(REPO))
        from pacact_sb3.evaluation.report import provenance

        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({**report, "provenance": provenance()}, indent=2))


if __name__ == "__main__":
    main()
