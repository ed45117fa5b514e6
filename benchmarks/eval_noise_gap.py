"""Issue 11: why stochastic training success (82-93%) exceeds deterministic success (73-81%) on Contour.

Rolls each policy (a PAC-ACT ``.zip`` or the BC checkpoint, both through :class:`~pacact_sb3.ACTActorCriticPolicy`
with c-step chunks) on the same validation episodes (reset seeds ``seed·10⁴ + i``, the project's
:func:`~pacact_sb3.evaluation.rollout.episode_seeds`, limit :func:`default_max_steps` = 600), deterministically
(the policy mean, as ``pacact eval``) and with chunks sampled at fixed log σ in the checkpoint's normalised action
units (the cpu preset's ``noise_space="normalized"``). Per setting it prints success, episode length, the failure
mode and where the probe is when it fails:

* failure mode: ``stall`` (timeout, the tip stayed within 5 mm of one point over the last 100 steps: the
  policy sits at a fixed point or a chunk-periodic limit cycle), ``wander`` (timeout while still moving),
  ``unstable`` (truncated by the simulator) or ``other``;
* phase: regions touched at the end (the Contour order is far → left → near → right), the tip's angle around the
  part (0° = far, 90° = left, 180° = near, 270° = right) and whether it is in contact (f_total ≥ 0.5 N);
* where the part is: each episode's random part offset (mm, x away from the robot, y to its left), and which
  episodes fail for every policy given;
* rescue (``--rescue``): each deterministic failure is re-run deterministically up to step ``--rescue-at`` and
  with sampled chunks after it: does noise get the stalled mean unstuck?

Example (issue 11; results/diagnosis/noise_gap_contour.json)::

    PYTHONPATH=.:envs python benchmarks/eval_noise_gap.py --policies BC=runs/bc/Contour/act \\
        s22=runs/ab/C/pac_ppo/MetalTouch-Contour-v0_s22/final_model.zip --log-std -4.5 -3.5 -2.5 --rescue -2.5
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import torch

from pacact_sb3.evaluation.rollout import default_max_steps, episode_seeds
from pacact_sb3.lerobot_bridge import checkpoint_env_kwargs

STALL_WINDOW, STALL_MM = 100, 5.0
CONTACT_N = 0.5


def load_policy(path: str, n_action_steps: int):
    """(ACTActorCriticPolicy, env kwargs): a PAC-ACT zip's policy, or the BC checkpoint wrapped (mean = BC chunk)."""
    from pacact_sb3 import ACTActorCriticPolicy
    from pacact_sb3.pac_ppo import PACPPO

    if path.endswith(".zip"):
        policy = PACPPO.load(path, device="cpu").policy
    else:
        from pacact_sb3.lerobot_bridge import load_act_checkpoint

        features = load_act_checkpoint(path)[0].config.input_features
        dim = 6 * n_action_steps
        space = gym.spaces.Box(-np.inf, np.inf, (dim,), np.float32)
        env = gym.make("MetalTouch-Contour-v0", **checkpoint_env_kwargs(features, path))
        policy = ACTActorCriticPolicy(env.observation_space, space, lambda _: 1e-6, pretrained_path=path,
                                      log_std_init=-2.5, noise_space="normalized",
                                      n_action_steps=n_action_steps)
        env.close()
    policy.eval()
    return policy, checkpoint_env_kwargs(policy.lerobot_config.input_features, policy.pretrained_path)


def set_correlation(policy, correlation: float) -> None:
    """Sample with AR(1) noise correlation ρ along the chunk's steps (``noise_correlation``; 0: independent)."""
    from stable_baselines3.common.distributions import DiagGaussianDistribution

    from pacact_sb3.distributions import ChunkCorrelatedGaussian

    size = policy.action_space.shape[0]
    policy.noise_correlation = correlation
    policy.action_dist = (ChunkCorrelatedGaussian(size, policy.step_action_dim, correlation) if correlation
                          else DiagGaussianDistribution(size))


def set_noise(policy, log_std: float | None) -> None:
    """Fix log σ (normalised units, as the cpu preset): the per-dimension action-std scale stays the policy's."""
    if policy.noise_space != "normalized":
        raise ValueError("this diagnosis reads log σ in normalised action units (noise_space='normalized')")
    if log_std is not None:
        with torch.no_grad():
            policy.log_std.fill_(log_std)


def run_episode(policy, env, seed: int, log_std: float | None, noise_from: int = 0) -> dict:
    """One episode: the mean (``log_std`` None) or sampled chunks from control step ``noise_from`` on."""
    base = env.unwrapped
    obs, info = env.reset(seed=seed)
    offset_mm = 1000 * (base.part_position - base._part_nominal)[:2]  # the episode's random part placement
    torch.manual_seed(seed)  # the same noise stream for every policy at one setting
    tips, forces, first_touch, queue = [], [], {}, []
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        if not queue:
            deterministic = log_std is None or steps < noise_from
            chunk, _ = policy.predict(obs, deterministic=deterministic)
            queue = list(np.asarray(chunk, dtype=np.float32).reshape(policy.n_action_steps, -1))
        obs, _, terminated, truncated, info = env.step(queue.pop(0))
        steps += 1
        forces.append(info["f_total"])
        tips.append(base.tip_position - base.part_position)
        for region, touched in enumerate(info["regions_touched"]):
            if touched and region not in first_touch:
                first_touch[region] = steps
    tips, forces = np.asarray(tips), np.asarray(forces)
    success = bool(info["is_success"])
    last = tips[-STALL_WINDOW:]
    moved_mm = 1000 * float(np.linalg.norm(np.diff(last, axis=0), axis=1).sum())  # path length
    spread_mm = 1000 * float(np.linalg.norm(last - last.mean(axis=0), axis=1).max())  # net: how far from one point
    if success:
        mode = "success"
    elif info.get("sim_unstable") or info.get("invalid_action"):
        mode = "unstable"
    elif truncated and steps >= env.spec.max_episode_steps:
        mode = "stall" if spread_mm < STALL_MM else "wander"
    else:
        mode = "other"
    # stall onset: the first step after which the tip never leaves 5 mm around where it ends up
    dist = np.linalg.norm(tips - last.mean(axis=0), axis=1)
    far = np.flatnonzero(dist > STALL_MM / 1000)
    return {"seed": seed, "success": success, "steps": steps, "mode": mode, "regions": int(info["n_regions_touched"]),
            "part_offset_mm": [round(float(v), 2) for v in offset_mm],
            "first_touch": {int(k): v for k, v in first_touch.items()},
            "end_angle_deg": float(np.degrees(np.arctan2(tips[-1, 1], tips[-1, 0])) % 360),
            "end_radius_mm": float(1000 * np.linalg.norm(tips[-1, :2])), "end_z_mm": float(1000 * tips[-1, 2]),
            "spread_last_mm": spread_mm,
            "end_in_contact": bool(forces[-STALL_WINDOW:].mean() >= CONTACT_N),
            "path_last_mm": moved_mm, "stall_from": int(far[-1] + 1) if len(far) else 0,
            "peak_force": float(forces.max())}


def summarise(label: str, setting: str, episodes: list[dict]) -> dict:
    fails = [e for e in episodes if not e["success"]]
    modes = {m: sum(e["mode"] == m for e in fails) for m in ("stall", "wander", "unstable", "other")}
    row = {"policy": label, "setting": setting, "success": float(np.mean([e["success"] for e in episodes])),
           "mean_steps": float(np.mean([e["steps"] for e in episodes])),
           "success_steps": float(np.mean([e["steps"] for e in episodes if e["success"]] or [np.nan])),
           "failures": len(fails), **{f"fail_{m}": n for m, n in modes.items()},
           "fail_regions": {r: sum(e["regions"] == r for e in fails) for r in range(4)},
           "fail_end_angle_deg": [round(e["end_angle_deg"]) for e in fails],
           "fail_in_contact": sum(e["end_in_contact"] for e in fails),
           "fail_end_radius_mm": [round(e["end_radius_mm"], 1) for e in fails],
           "fail_end_z_mm": [round(e["end_z_mm"], 1) for e in fails],
           "fail_stall_from": [e["stall_from"] for e in fails if e["mode"] == "stall"]}
    print(f"{label:>6} {setting:>14} | {row['success']:5.0%} | {row['mean_steps']:6.1f} | "
          f"{row['success_steps']:6.1f} | {len(fails):3d} | {modes['stall']:3d} {modes['wander']:3d} "
          f"{modes['unstable']:3d} {modes['other']:3d} | {row['fail_regions']} | contact {row['fail_in_contact']} | "
          f"angles {row['fail_end_angle_deg']} | r mm {row['fail_end_radius_mm']} | z mm {row['fail_end_z_mm']}",
          flush=True)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policies", nargs="+", required=True, help="LABEL=PATH (a PAC-ACT .zip or an ACT folder)")
    parser.add_argument("--env", default="MetalTouch-Contour-v0")
    parser.add_argument("--seed", type=int, default=1000, help="validation seed (reset seeds seed·10⁴ + i)")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--n-action-steps", type=int, default=10, help="c for the BC checkpoint (zips keep theirs)")
    parser.add_argument("--log-std", type=float, nargs="*", default=[-4.5, -3.5, -2.5],
                        help="evaluation log σ, normalised action units")
    parser.add_argument("--rescue", type=float, default=None, help="re-run deterministic failures with this log σ "
                                                                    "from --rescue-at on")
    parser.add_argument("--rescue-at", type=int, default=300)
    parser.add_argument("--correlation", type=float, default=0.0,
                        help="AR(1) correlation ρ of the noise along the chunk (noise_correlation); 0: independent")
    parser.add_argument("--json", help="write rows and episodes here")
    args = parser.parse_args()
    torch.set_num_threads(1)

    seeds = episode_seeds([args.seed], args.episodes)
    max_steps = default_max_steps(args.env)
    print(f"{args.env}: {args.episodes} episodes (reset seeds {seeds[0]}..{seeds[-1]}), limit {max_steps}; "
          f"failure = stall (< {STALL_MM} mm in the last {STALL_WINDOW} steps) / wander / unstable / other; "
          f"regions far(0°) → left(90°) → near(180°) → right(270°)")
    print(f"{'policy':>6} {'setting':>14} | succ. | steps  | s.succ | fail | stl wnd uns oth | regions at failure")
    rows, episodes_out, start = [], {}, time.perf_counter()
    for item in args.policies:
        label, path = item.split("=", 1)
        policy, env_kwargs = load_policy(path, args.n_action_steps)
        set_correlation(policy, args.correlation)
        env = gym.make(args.env, max_episode_steps=max_steps, **env_kwargs)
        settings = [("deterministic", None)] + [(f"log σ {s:+.1f}", s) for s in args.log_std]
        det = None
        for name, log_std in settings:
            set_noise(policy, log_std)
            eps = [run_episode(policy, env, seed, log_std) for seed in seeds]
            det = eps if log_std is None else det
            rows.append(summarise(label, name, eps))
            episodes_out[f"{label} {name}"] = eps
        if args.rescue is not None:
            set_noise(policy, args.rescue)
            failed = [e["seed"] for e in det if not e["success"]]
            eps = [run_episode(policy, env, seed, args.rescue, noise_from=args.rescue_at) for seed in failed]
            rescued = sum(e["success"] for e in eps)
            name = f"rescue {args.rescue:+.1f}@{args.rescue_at}"
            print(f"{label:>6} {name:>14} | {rescued}/{len(failed)} deterministic failures succeed with noise after "
                  f"step {args.rescue_at}; their success steps {[e['steps'] for e in eps if e['success']]}",
                  flush=True)
            rows.append({"policy": label, "setting": name, "rescued": rescued, "of": len(failed),
                         "rescue_steps": [e["steps"] for e in eps if e["success"]]})
            episodes_out[f"{label} {name}"] = eps
        env.close()
    deterministic = {k: {e["seed"] for e in v if not e["success"]} for k, v in episodes_out.items()
                     if k.endswith(" deterministic")}
    common = sorted(set.intersection(*deterministic.values())) if deterministic else []
    offsets = {e["seed"]: e["part_offset_mm"] for e in next(iter(episodes_out.values()))}
    print(f"deterministic failures shared by all {len(deterministic)} policies: {len(common)}; part offsets (mm) "
          f"{[offsets[s] for s in common]}")
    wall = time.perf_counter() - start
    print(f"wall {wall:.0f} s")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        with open(args.json, "w") as f:
            json.dump({"env": args.env, "seed": args.seed, "correlation": args.correlation,
                       "episodes": args.episodes, "max_steps": max_steps, "policies": args.policies,
                       "wall_s": wall, "rows": rows,
                       "shared_deterministic_failures": common, "per_episode": episodes_out}, f,
                      indent=1)


if __name__ == "__main__":
    main()
