"""Metal Touch env throughput: control steps per second on one CPU core.

Three settings: physics only (``cameras=()``), both cameras rendered every step, and both cameras rendered
only every ``c``-th step (``env.unwrapped.render_observations`` toggled as the chunk wrapper does: only the
observation after the last inner step of a chunk is read). The action sequence is one recorded expert
episode, replayed from the same seeded reset, so every setting steps through the same contacts; the IK and
resets are not timed.

    .venv/bin/python benchmarks/bench_env.py --steps 2000 --image-size 96
"""

from __future__ import annotations

import argparse
import cProfile
import os
import platform
import pstats
import time

# One core, no helper thread pools (the env itself uses none; this keeps the number honest). The GL
# settings are pacact_sb3's, set here too because mujoco reads MUJOCO_GL when it is first imported.
for _var, _value in (("OMP_NUM_THREADS", "1"), ("MKL_NUM_THREADS", "1"), ("OPENBLAS_NUM_THREADS", "1"),
                     ("LP_NUM_THREADS", "1"), ("MUJOCO_GL", "egl"), ("EGL_PLATFORM", "surfaceless")):
    os.environ.setdefault(_var, _value)

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pacact_envs  # noqa: E402,F401  (registers the env ids)
from pacact_envs.metal_touch import MetalTouchExpert  # noqa: E402

SEED = 0


def expert_actions(env_id: str) -> list[np.ndarray]:
    """One expert episode's joint targets (state-only env, variability 0)."""
    env = gym.make(env_id, cameras=()).unwrapped
    obs, _ = env.reset(seed=SEED)
    expert = MetalTouchExpert(env, variability=0.0, seed=SEED)
    expert.reset()
    actions = []
    for _ in range(600):
        action = expert.act(obs)
        actions.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    env.close()
    return actions


def run(env_id: str, actions: list[np.ndarray], steps: int, cameras: tuple[str, ...], image_size: int,
        render_every: int, profile: cProfile.Profile | None = None, visual_meshes: bool = False) -> tuple[float, float]:
    """Mean control steps/s over ``steps`` env.step calls (resets excluded): by wall clock and by this
    process's CPU time (the latter is robust to other processes competing for the core)."""
    env = gym.make(env_id, cameras=cameras, image_size=image_size, visual_meshes=visual_meshes).unwrapped
    env.reset(seed=SEED)
    for action in actions[:5]:  # warm-up: renderer/GL context creation is a one-off cost
        env.step(action)
    env.reset(seed=SEED)
    elapsed, cpu, i, k = 0.0, 0.0, 0, 0
    while i < steps:
        if k == len(actions):
            env.reset(seed=SEED)
            k = 0
        env.render_observations = (i % render_every) == render_every - 1
        if profile is not None:
            profile.enable()
        start, start_cpu = time.perf_counter(), time.process_time()
        _, _, terminated, truncated, _ = env.step(actions[k])
        elapsed += time.perf_counter() - start
        cpu += time.process_time() - start_cpu
        if profile is not None:
            profile.disable()
        i, k = i + 1, k + 1
        if terminated or truncated:
            k = len(actions)
    env.close()
    return steps / elapsed, steps / cpu


def raw_physics_rate(env_id: str, actions: list[np.ndarray], steps: int) -> tuple[float, float]:
    """mj_step alone (same substeps per control step): the ceiling for physics-only env.step."""
    env = gym.make(env_id, cameras=()).unwrapped
    env.reset(seed=SEED)
    model, data = env.model, env.data
    start, start_cpu = time.perf_counter(), time.process_time()
    for i in range(steps):
        if i % len(actions) == 0:
            env.reset(seed=SEED)  # replay from the same start, as run() does (untimed there; cheap here)
        data.ctrl[:] = actions[i % len(actions)]
        mujoco.mj_step(model, data, nstep=env.n_substeps)
    rates = steps / (time.perf_counter() - start), steps / (time.process_time() - start_cpu)
    env.close()
    return rates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="MetalTouch-Cross-v0")
    parser.add_argument("--steps", type=int, default=2000, help="timed control steps per setting")
    parser.add_argument("--image-size", type=int, default=96)
    parser.add_argument("--chunk", type=int, default=8, help="render every c-th step in the chunked setting")
    parser.add_argument("--profile", action="store_true", help="cProfile env.step in the physics-only run")
    args = parser.parse_args()

    pinned = "no"
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
        pinned = f"core {sorted(os.sched_getaffinity(0))[0]}"
    actions = expert_actions(args.env)
    n_sub = gym.make(args.env, cameras=()).unwrapped.n_substeps

    both = ("front", "wrist")
    size = args.image_size
    profile = cProfile.Profile() if args.profile else None
    rows = [
        ("mj_step only (no env code)", "-", raw_physics_rate(args.env, actions, args.steps)),
        ("physics only (cameras=())", "-", run(args.env, actions, args.steps, (), size, 1, profile)),
        ("both cameras, every step", f"{size}", run(args.env, actions, args.steps, both, size, 1)),
        ("both cameras, every step, visual_meshes=True", f"{size}",
         run(args.env, actions, args.steps, both, size, 1, visual_meshes=True)),
        (f"both cameras, every {args.chunk}th step", f"{size}",
         run(args.env, actions, args.steps, both, size, args.chunk)),
    ]
    print(f"{args.env}: {args.steps} control steps per setting, {n_sub} physics substeps each, "
          f"expert episode of {len(actions)} actions replayed; pinned: {pinned}; "
          f"MuJoCo {mujoco.__version__}, MUJOCO_GL={os.environ.get('MUJOCO_GL')}, "
          f"{platform.processor() or platform.machine()}")
    print()
    print("| setting | image size | steps/s (wall) | ms/step (wall) | steps/s (CPU time) | ms/step (CPU) |")
    print("|---|---|---:|---:|---:|---:|")
    for name, image, (wall, cpu) in rows:
        print(f"| {name} | {image} | {wall:,.0f} | {1000 / wall:.2f} | {cpu:,.0f} | {1000 / cpu:.2f} |")
    physics, bare = rows[1][2][1], rows[0][2][1]
    print()
    print(f"physics-only target >= 1000 steps/s (CPU time): {'met' if physics >= 1000 else 'MISSED'} "
          f"({physics:,.0f}); env overhead over bare mj_step: {1e6 / physics - 1e6 / bare:.0f} us/step")
    if profile is not None:
        print()
        pstats.Stats(profile).sort_stats("tottime").print_stats(12)


if __name__ == "__main__":
    main()
