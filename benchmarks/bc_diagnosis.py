"""Why state-only BC (the ``cpu`` preset) solves Contour but not Diamond / Cross: figures, not impressions.

For each task it prints, from a recorded dataset, a BC checkpoint trained on it and a few fresh expert and
BC episodes:

1. **Demonstrations**: episode length, and how consistent the expert is as a function of what the policy
   sees. Every frame's 10-step future probe-tip displacement (the expert's motion) is compared with that of
   its nearest neighbour in the policy's normalised input space (joints + part position, the dataset's mean/std)
   among the frames of *other* demonstrations, and with its nearest revisit in the *same* demonstration
   (>= 10 steps apart). A large disagreement at a small input distance is aliasing: the same observation
   followed by different expert actions. The 1-NN error is the error of a nearest-neighbour BC policy, a floor
   that no state-only policy does much better than on such frames.
2. **Open loop**: the BC policy's first-10-action error against the expert (tip-space, mm) on training-demo
   states and on held-out expert states (fresh seeds), split by expert phase (lateral move, descend, dwell,
   ascend): underfitting shows as a large training error, aliasing as a large error concentrated in the
   phases that share states.
3. **Closed loop**: BC episodes from validation seeds: regions touched, where the probe is at the end (the
   next untouched stop, its horizontal distance, the height above the contact surface), and whether it
   oscillates (tip path length over the last 100 steps vs the extent of that path, vertical reversals).

    PYTHONPATH=.:envs OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bc_diagnosis.py \
        --runs /work/main/runs/bc --tasks Contour Diamond Cross
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pandas as pd
import torch
from pacact_envs.metal_touch import MetalTouchExpert
from pacact_envs.metal_touch.tasks import stop_position

from pacact_sb3.lerobot_bridge import checkpoint_env_kwargs, load_act_checkpoint

HORIZON = 10  # the executed part of a chunk (n_action_steps)
PHASES = ("lateral", "descend", "dwell", "ascend")  # dwell/descend/ascend: within 3 mm of a stop


class TipFK:
    """Probe-tip position of joint vectors (forward kinematics on a private MjData)."""

    def __init__(self, env) -> None:
        self.env = env.unwrapped
        self.data = mujoco.MjData(self.env.model)

    def __call__(self, q: np.ndarray) -> np.ndarray:
        q = np.atleast_2d(q)
        out = np.empty((len(q), 3))
        for i, row in enumerate(q):
            self.data.qpos[self.env._qadr] = row
            mujoco.mj_kinematics(self.env.model, self.data)
            out[i] = self.data.site_xpos[self.env._tip_site]
        return out


def load_dataset(root: Path) -> list[dict[str, np.ndarray]]:
    frame = pd.concat([pd.read_parquet(f) for f in sorted((root / "data").rglob("*.parquet"))])
    episodes = []
    for _, ep in frame.groupby("episode_index", sort=True):
        ep = ep.sort_values("frame_index")
        episodes.append({k: np.stack(ep[k].to_numpy()).astype(np.float64)
                         for k in ("observation.state", "observation.environment_state", "action")})
    return episodes


def expert_episodes(env_id: str, env_kwargs: dict, seeds: list[int]) -> list[dict[str, np.ndarray]]:
    """Fresh expert demonstrations (held out: seeds the datasets never used)."""
    env = gym.make(env_id, max_episode_steps=600, **env_kwargs)
    episodes = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        expert = MetalTouchExpert(env, variability=1.0, seed=seed)
        expert.reset()
        rows = {"observation.state": [], "observation.environment_state": [], "action": []}
        done = False
        while not done:
            action = expert.act(obs)
            rows["observation.state"].append(obs["observation.state"])
            rows["observation.environment_state"].append(obs["observation.environment_state"])
            rows["action"].append(action)
            obs, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
        episodes.append({k: np.asarray(v, dtype=np.float64) for k, v in rows.items()})
    env.close()
    return episodes


def annotate(episodes: list[dict], fk: TipFK) -> None:
    """Add tip positions, 10-step future tip displacement of the expert and a phase label per frame."""
    for ep in episodes:
        tip = fk(ep["observation.state"])
        cmd = fk(ep["action"])  # tip position the commanded joints would put the tip at
        n = len(tip)
        future = cmd[np.minimum(np.arange(n) + HORIZON - 1, n - 1)]
        ep["tip"], ep["cmd"], ep["future"] = tip, cmd, future - tip
        step = cmd - np.vstack([tip[:1], cmd[:-1]])  # commanded motion of this step
        rel = tip - ep["observation.environment_state"][:, :3]  # the part position (progress flags after it)
        near = np.min([np.linalg.norm(rel[:, :2] - stop_position(s, fk.env.geometry)[:2], axis=1)
                       for s in fk.env.task.stops], axis=0) < 0.003  # within 3 mm of a stop, horizontally
        phase = np.full(n, "lateral", dtype=object)
        phase[near & (step[:, 2] < -1e-4)] = "descend"
        phase[near & (step[:, 2] > 1e-4)] = "ascend"
        phase[near & (np.abs(step[:, 2]) <= 1e-4)] = "dwell"
        ep["phase"] = phase


def policy_inputs(ep: dict, stats: dict) -> np.ndarray:
    # as LeRobot's normaliser: (x - mean) / (std + 1e-8)
    s = (ep["observation.state"] - stats["state_mean"]) / (stats["state_std"] + 1e-8)
    e = (ep["observation.environment_state"] - stats["env_mean"]) / (stats["env_std"] + 1e-8)
    return np.hstack([s, e])


def consistency(episodes: list[dict], stats: dict) -> dict:
    """Nearest-neighbour disagreement of the expert's 10-step motion across and within demonstrations."""
    x = [policy_inputs(ep, stats) for ep in episodes]
    cross_err, cross_dist, within_err, within_dist, opposite = [], [], [], [], []
    for i, ep in enumerate(episodes):
        others = np.vstack([x[j] for j in range(len(episodes)) if j != i])
        others_future = np.vstack([episodes[j]["future"] for j in range(len(episodes)) if j != i])
        d = np.linalg.norm(x[i][:, None, :] - others[None], axis=2)
        nn = d.argmin(1)
        cross_dist.append(d[np.arange(len(nn)), nn])
        err = np.linalg.norm(ep["future"] - others_future[nn], axis=1)
        cross_err.append(err)
        dots = np.sum(ep["future"] * others_future[nn], axis=1)
        moving = (np.linalg.norm(ep["future"], axis=1) > 2e-3) & (np.linalg.norm(others_future[nn], axis=1) > 2e-3)
        opposite.append(moving & (dots < 0))
        dd = np.linalg.norm(x[i][:, None, :] - x[i][None], axis=2)
        t = np.arange(len(dd))
        dd[np.abs(t[:, None] - t[None]) < HORIZON] = np.inf
        nn_w = dd.argmin(1)
        within_dist.append(dd[t, nn_w])
        within_err.append(np.linalg.norm(ep["future"] - ep["future"][nn_w], axis=1))
    cross_err, cross_dist = np.concatenate(cross_err) * 1e3, np.concatenate(cross_dist)
    within_err, within_dist = np.concatenate(within_err) * 1e3, np.concatenate(within_dist)
    motion = np.concatenate([np.linalg.norm(ep["future"], axis=1) for ep in episodes]) * 1e3
    close = within_dist < np.median(cross_dist)  # a revisit as close as a typical other-demo neighbour
    return {
        "frames": int(len(cross_err)),
        "mean_10step_motion_mm": float(motion.mean()),
        "nn_other_demo_input_dist_median": float(np.median(cross_dist)),
        "nn_other_demo_motion_err_mm_mean": float(cross_err.mean()),
        "nn_other_demo_motion_err_mm_p90": float(np.percentile(cross_err, 90)),
        "nn_other_demo_opposite_motion_frac": float(np.concatenate(opposite).mean()),
        "revisit_frac": float(close.mean()),
        "revisit_motion_err_mm_mean": float(within_err[close].mean()) if close.any() else 0.0,
        "revisit_frames_err_gt_5mm_frac": float((close & (within_err > 5)).mean()),
    }


def open_loop_error(episodes: list[dict], policy, pre, post, fk: TipFK) -> dict:
    """Tip-space error (mm) of the policy's first 10 actions vs the expert's, by phase."""
    errs, phases = [], []
    for ep in episodes:
        n = len(ep["action"])
        batch = {"observation.state": torch.as_tensor(ep["observation.state"], dtype=torch.float32),
                 "observation.environment_state": torch.as_tensor(ep["observation.environment_state"],
                                                                 dtype=torch.float32)}
        with torch.inference_mode():
            chunk = post(policy.predict_action_chunk(pre(batch))).numpy()[:, :HORIZON]  # n x 10 x 6
        idx = np.minimum(np.arange(n)[:, None] + np.arange(HORIZON)[None], n - 1)
        expert_tip = ep["cmd"][idx]  # n x 10 x 3
        pred_tip = fk(chunk.reshape(-1, 6)).reshape(n, HORIZON, 3)
        errs.append(np.linalg.norm(pred_tip - expert_tip, axis=2).mean(1) * 1e3)
        phases.append(ep["phase"])
    errs, phases = np.concatenate(errs), np.concatenate(phases)
    out = {"all": float(errs.mean())}
    for p in PHASES:
        if (phases == p).any():
            out[p] = float(errs[phases == p].mean())
            out[p + "_frac"] = float((phases == p).mean())
    return out


def closed_loop(env_id: str, env_kwargs: dict, path: Path, seeds: list[int], max_steps: int) -> list[dict]:
    from pacact_sb3.evaluation.runners import LeRobotACTRunner

    runner = LeRobotACTRunner(path)
    env = gym.make(env_id, max_episode_steps=max_steps, **env_kwargs)
    base = env.unwrapped
    out = []
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        runner.reset()
        tips, touched_at, done, steps = [], {}, False, 0
        while not done:
            action, _ = runner.act(obs)
            obs, _, terminated, truncated, info = env.step(action)
            steps += 1
            tips.append(base.tip_position - base.part_position)
            for r in np.flatnonzero(base.touched):
                touched_at.setdefault(int(r), steps)
            done = terminated or truncated
        tips = np.asarray(tips)
        stops = base.task.stops
        # next stop in task order whose region is untouched (the centre counts as visited once the region
        # after it is touched)
        from pacact_envs.metal_touch.scene import REGION_NAMES

        next_stop = next((s for s in stops if s != "center" and not base.touched[REGION_NAMES.index(s)]), None)
        tail = tips[-100:]
        rec = {"seed": seed, "success": bool(info["is_success"]), "steps": steps,
               "regions": int(base.touched.sum()), "touched_at_step": touched_at,
               "tail_path_mm": float(np.linalg.norm(np.diff(tail, axis=0), axis=1).sum() * 1e3),
               "tail_extent_mm": float(np.linalg.norm(tail.max(0) - tail.min(0)) * 1e3),
               "tail_vertical_reversals": int(np.sum(np.diff(np.sign(np.round(np.diff(tail[:, 2]) * 1e4))) != 0))}
        if next_stop is not None:
            target = stop_position(next_stop, base.geometry)
            rec.update(next_stop=next_stop,
                       end_horizontal_dist_mm=float(np.linalg.norm(tips[-1, :2] - target[:2]) * 1e3),
                       end_height_above_surface_mm=float((tips[-1, 2] - target[2]) * 1e3),
                       min_height_near_stop_mm=float(
                           min([(t[2] - target[2]) * 1e3 for t in tips
                                if np.linalg.norm(t[:2] - target[:2]) < 0.004] or [np.nan])))
        out.append(rec)
    env.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=Path, default=Path("runs/bc"), help="folder with <Task>/dataset, <Task>/act")
    parser.add_argument("--tasks", nargs="+", default=["Contour", "Diamond", "Cross"])
    parser.add_argument("--heldout", type=int, default=5, help="fresh expert episodes (seeds 90000+i)")
    parser.add_argument("--train-episodes", type=int, default=5, help="training demos for the open-loop error")
    parser.add_argument("--rollouts", type=int, default=5, help="BC episodes (seeds 1000*10000+i)")
    parser.add_argument("--max-steps", type=int, default=600)
    parser.add_argument("--env-kwargs", type=json.loads, default={}, help="extra env kwargs (JSON)")
    parser.add_argument("--json", type=Path, help="also write every figure here")
    args = parser.parse_args()
    torch.set_num_threads(1)
    report = {}
    for task in args.tasks:
        t0 = time.perf_counter()
        env_id = f"MetalTouch-{task}-v0"
        root = args.runs / task
        policy, pre, post = load_act_checkpoint(root / "act")
        env_kwargs = {**checkpoint_env_kwargs(policy.config.input_features, root / "act"), **args.env_kwargs}
        info = json.loads((root / "act" / "pretrain_info.json").read_text())
        ds_stats = json.loads((root / "dataset" / "meta" / "stats.json").read_text())
        stats = {"state_mean": np.array(ds_stats["observation.state"]["mean"]),
                 "state_std": np.array(ds_stats["observation.state"]["std"]),
                 "env_mean": np.array(ds_stats["observation.environment_state"]["mean"]),
                 "env_std": np.array(ds_stats["observation.environment_state"]["std"])}
        fk = TipFK(gym.make(env_id, **env_kwargs))
        train = load_dataset(root / "dataset")
        heldout = expert_episodes(env_id, env_kwargs, [90_000 + i for i in range(args.heldout)])
        annotate(train, fk)
        annotate(heldout, fk)
        r = {"demos": len(train), "demo_len_mean": float(np.mean([len(e["action"]) for e in train])),
             "pretrain_steps": info["steps"], "final_train_loss_l1": info["final_loss"],
             "env_state_std": stats["env_std"].tolist(),
             "consistency": consistency(train, stats),
             "open_loop_train_mm": open_loop_error(train[: args.train_episodes], policy, pre, post, fk),
             "open_loop_heldout_mm": open_loop_error(heldout, policy, pre, post, fk),
             "rollouts": closed_loop(env_id, env_kwargs, root / "act",
                                     [1000 * 10_000 + i for i in range(args.rollouts)], args.max_steps)}
        r["seconds"] = time.perf_counter() - t0
        report[task] = r
        print(f"\n=== {task} ({r['demos']} demos, {r['demo_len_mean']:.0f} steps each; BC {info['steps']} steps, "
              f"final L1 loss {info['final_loss']:.3f}; {r['seconds']:.0f} s)")
        print("env_state std:", ", ".join(f"{v:.2g}" for v in r["env_state_std"]))
        print("consistency:", json.dumps({k: round(v, 3) for k, v in r["consistency"].items()}))
        for key in ("open_loop_train_mm", "open_loop_heldout_mm"):
            print(f"{key}:", json.dumps({k: round(v, 2) for k, v in r[key].items()}))
        for rec in r["rollouts"]:
            print("rollout:", json.dumps({k: (round(v, 1) if isinstance(v, float) else v) for k, v in rec.items()}))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
