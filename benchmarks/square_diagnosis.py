"""Square Assembly diagnostics behind the README's "Square Assembly" section, one subcommand each.

``failures CKPT N``: how a LeRobot checkpoint's first N validation episodes end (progress stage, closest and final
end-effector-to-handle distance, how far the nut moved, whether it is held). ``timeline CKPT N``: the step of each
episode's grasp, missed grasp (fingers closed on nothing) and success. ``trace CKPT N``: each failed episode every
50 steps (stage, grasp, fingers, handle distance, the nut's height, peg offset and yaw, force). ``releases CKPT N``:
where the failed episodes that lifted the nut let go of it (distance and yaw to the peg, height, fingers, force).
``reward-terms CKPT N``: each shaped reward term summed per episode and its share of the return's variance.
``rl-mechanism LOGS C``: per PAC-ACT run of a ``pacact train`` log folder, the episodes it saw (c control steps per
chunk) and its critic's explained variance, approx KL and stochastic rollout success, from the tensorboard logs
(``--until N``: the first N chunk steps, to compare runs at one budget; ``--kl``: also how far each update moves the
policy and how far it is from the BC; with ``ReplayFailedStarts``, the replayed share and success per quarter).
``stages EVAL...``: where each evaluation's failed episodes stopped (the last
progress stage they reached), from the JSON a test evaluation wrote (``pacact eval``'s ``results.json`` or ``pacact
demo``'s ``eval_*.json``), no episode rerun. ``overlap EVAL...``: whether evaluations on the same test episodes fail
the same ones: episodes failed by k of them against what independent failures at each one's rate would give.
``start-states EVAL...``: the start states (nut heading, yaw error, reach) of the episodes they fail::

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/square_diagnosis.py failures runs/sq3/act200_4000 12
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/square_diagnosis.py timeline runs/sq3h/act200_6000_c8 30
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/square_diagnosis.py reward-terms runs/sq3/act200_6000_c8 16
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/square_diagnosis.py releases runs/demo_square_c2/act_pacact_s22 60
    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/square_diagnosis.py trace runs/c4_48k/act_pacact_s22 60
    .venv/bin/python benchmarks/square_diagnosis.py rl-mechanism runs/exp/Square/logs 8
    .venv/bin/python benchmarks/square_diagnosis.py stages runs/demo_square_c2/eval_bc.json \
        runs/demo_square_c2/eval_final_s*.json
    .venv/bin/python benchmarks/square_diagnosis.py overlap runs/c4_48k/eval_final_s*.json
    .venv/bin/python benchmarks/square_diagnosis.py start-states runs/c4_48k/eval_final_s*.json
"""

from __future__ import annotations

import argparse
import collections
import glob
import itertools
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import torch
from pacact_envs.square_assembly.env import STAGE_NAMES

from pacact_sb3.evaluation.rollout import episode_seeds
from pacact_sb3.evaluation.runners import LeRobotACTRunner
from pacact_sb3.metrics import VALIDATION_SEED

ENV_ID = "SquareAssembly-v0"
MISS_OPENING = 0.01  # m between the fingers: closed on nothing (the handle holds them ~0.02 apart)


def episodes(checkpoint: str, n: int, track: bool = False, **env_kwargs):
    """Yield ``(env, [(info, handle distance)] per step, the nut's start position)`` after each of the
    checkpoint's first ``n`` validation episodes (deterministic); ``track``: each info also holds whether the nut is
    grasped, its distance to the peg axis, its yaw error (degrees) and its height above its resting height."""
    runner = LeRobotACTRunner(checkpoint)
    env = gym.make(ENV_ID, **{**runner.env_kwargs(), **env_kwargs})
    for seed in episode_seeds([VALIDATION_SEED], n):
        obs, _ = env.reset(seed=seed)
        runner.reset()
        infos, start = [], env.unwrapped.nut_position.copy()
        for _ in range(env.unwrapped.spec.max_episode_steps or 500):
            obs, _, terminated, truncated, info = env.step(runner.act(obs)[0])
            info = {**info, "gripper_opening": env.unwrapped.gripper_opening}
            if track:
                square = env.unwrapped
                info.update(grasping=square.is_grasping(), peg_xy=square.nut_peg_distance(),
                            nut_height=float(square.nut_position[2] - square.nut_rest_z),
                            yaw_error=float(np.degrees(square.nut_yaw_error())))
            infos.append((info, float(np.linalg.norm(env.unwrapped.handle_position - env.unwrapped.eef_position))))
            if terminated or truncated:
                break
        yield env.unwrapped, infos, start


def first_grasp(infos: list) -> int | None:
    """The step at which an episode first reached the "grasped" stage (None: never)."""
    return next((t for t, (info, _) in enumerate(infos) if info["n_regions_touched"] >= 1), None)


def failures(checkpoint: str, n: int) -> None:
    for i, (env, infos, start) in enumerate(episodes(checkpoint, n)):
        distances = [d for _, d in infos]
        print(f"episode {i}: steps {len(infos)}, success {bool(infos[-1][0]['is_success'])}, "
              f"stage {max(info['n_regions_touched'] for info, _ in infos)}, handle distance min "
              f"{min(distances):.3f} / final {distances[-1]:.3f} m, nut moved "
              f"{np.linalg.norm(env.nut_position[:2] - start[:2]):.3f} m, grasping {env.is_grasping()}")


def releases(checkpoint: str, n: int) -> None:
    """Where each failed episode that lifted the nut let go of it: the step of its last grasp, the nut's distance
    to the peg axis and yaw error (modulo 90 degrees) then, its height above the table, how far the fingers had
    opened two steps later, and the largest force of the 10 steps before."""
    for i, (_, infos, _) in enumerate(episodes(checkpoint, n, track=True)):
        stage = max(info["n_regions_touched"] for info, _ in infos)
        if infos[-1][0]["is_success"] or stage < 2:
            continue
        last = max(t for t, (info, _) in enumerate(infos) if info["grasping"])
        at, later = infos[last][0], infos[min(last + 2, len(infos) - 1)][0]
        force = max(info["f_total"] for info, _ in infos[max(0, last - 10):last + 1])
        print(f"episode {i}: stage {stage}, last grasp at step {last} of {len(infos)}, nut to peg axis "
              f"{at['peg_xy']:.3f} m, yaw error {at['yaw_error']:+.0f} deg, height {at['nut_height']:.3f} m, "
              f"fingers then / 2 steps later {at['gripper_opening']:.3f} / {later['gripper_opening']:.3f} m, "
              f"max force before {force:.0f} N")


def reward_terms(checkpoint: str, n: int) -> None:
    sums = [{key: sum(info["reward_terms"][key] for info, _ in infos) for key in infos[0][0]["reward_terms"]}
            for _, infos, _ in episodes(checkpoint, n, reward_mode="shaped")]
    returns = np.array([sum(s.values()) for s in sums])
    print(f"return over {n} episodes: mean {returns.mean():.2f}, std {returns.std():.2f}")
    for key in sums[0]:
        term = np.array([s[key] for s in sums])
        share = np.cov(term, returns)[0, 1] / returns.var(ddof=1)  # Cov(term, R) / Var(R): the shares sum to 1
        print(f"  {key:<14} mean {term.mean():7.2f}  std {term.std():6.2f}  share of the return variance {share:5.2f}")


def timeline(checkpoint: str, n: int) -> None:
    """When each episode grasps, when its fingers first close on nothing (a missed grasp), whether they open
    again, and how many of the run's control steps come after a miss that nothing followed."""
    wasted = total = 0
    for i, (_, infos, _) in enumerate(episodes(checkpoint, n)):
        grasp = first_grasp(infos)
        miss = next((t for t, (info, _) in enumerate(infos[:grasp])
                     if info["gripper_opening"] < MISS_OPENING), None)
        reopened = miss is not None and any(info["gripper_opening"] > 0.04 for info, _ in infos[miss:])
        success = next((t for t, (info, _) in enumerate(infos) if info["is_success"]), None)
        total += len(infos)
        if miss is not None and grasp is None:
            wasted += len(infos) - miss
        print(f"episode {i}: steps {len(infos)}, grasp at {grasp}, missed grasp at {miss} (opened again: "
              f"{reopened}), success at {success}, stage {max(info['n_regions_touched'] for info, _ in infos)}")
    print(f"control steps after a miss that no grasp followed: {wasted}/{total} ({wasted / total:.0%})")


def trace(checkpoint: str, n: int, every: int = 50) -> None:
    """Each failed validation episode every ``every`` steps: stage, grasp, finger opening, end-effector-to-handle
    distance, the nut's height, its distance to the peg axis and yaw error, the contact force."""
    for i, (_, infos, _) in enumerate(episodes(checkpoint, n, track=True)):
        if infos[-1][0]["is_success"]:
            continue
        grasp = first_grasp(infos)
        print(f"episode {i}: stage {infos[-1][0]['n_regions_touched']}, first grasp at {grasp}, steps {len(infos)}")
        for t in range(0, len(infos), every):
            info, distance = infos[t]
            print(f"  step {t:3d}: stage {info['n_regions_touched']}, grasping {int(info['grasping'])}, fingers "
                  f"{info['gripper_opening']:.3f} m, handle {distance:.3f} m, nut height {info['nut_height']:+.3f} m, "
                  f"peg axis {info['peg_xy']:.3f} m, yaw {info['yaw_error']:+4.0f} deg, force {info['f_total']:5.1f} N")


def per_quarter(values: np.ndarray) -> str:
    """The means of a logged series' four quarters (fewer for a shorter series), as ``a / b / c / d``."""
    return " / ".join(f"{q.mean():.3g}" for q in np.array_split(values, min(4, len(values))))


def rl_mechanism(logs: str, chunk: int, until: int | None = None, kl: bool = False) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    for run in sorted(glob.glob(f"{logs}/pac_ppo/*_s*")):
        series: dict[str, dict[int, float]] = {}  # tag -> step -> value, over every (resumed) part of the run
        for part in sorted(glob.glob(f"{run}/tb/PACPPO_*")):
            events = EventAccumulator(part)
            events.Reload()
            for tag in events.Tags()["scalars"]:
                series.setdefault(tag, {}).update({e.step: e.value for e in events.Scalars(tag)
                                                   if until is None or e.step <= until})
        scalars = {tag: np.array([v for _, v in sorted(values.items())]) for tag, values in series.items()}
        if "train/explained_variance" not in scalars:  # a run that has not finished its first update yet
            print(f"{run.rsplit('/', 1)[1]}: no update logged yet")
            continue
        chunks = max(max(values) for values in series.values())
        if "rollout/ep_len_mean" in scalars:
            length = scalars["rollout/ep_len_mean"].mean()  # control steps
            success = scalars["rollout/success_rate"]
            tenth = max(1, len(success) // 10)
            episodes = (f"episodes ~{chunks * chunk / length:.0f} (mean length {length:.0f} steps), rollout success "
                        f"first / last tenth {success[:tenth].mean():.2f} / {success[-tenth:].mean():.2f}")
        else:
            episodes = "no episode finished yet"
        print(f"{run.rsplit('/', 1)[1]}: {chunks} chunks, {episodes}, critic explained variance mean "
              f"{scalars['train/explained_variance'].mean():.2f}, approx KL {scalars['train/approx_kl'].mean():.3f}")
        if kl:  # how far each update moves the policy (the β1 term's KL to π_old, clipping) and how far from the BC
            print(f"  KL to π_old per quarter of the updates {per_quarter(scalars['train/kl'])}, "
                  f"approx KL max {scalars['train/approx_kl'].max():.3f}, clip fraction mean "
                  f"{scalars['train/clip_fraction'].mean():.3f}")
            if "rollout/baseline_d_normalized" in scalars:  # Eq. (9)'s d = ‖μ_θ − μ_base‖², normalised units
                print(f"  distance to the BC d per quarter {per_quarter(scalars['rollout/baseline_d_normalized'])}")
        if "rollout/replayed_share" in scalars:  # ReplayFailedStarts: means over the rollouts that logged each
            print(f"  replayed starts' share per quarter {per_quarter(scalars['rollout/replayed_share'])}, success of "
                  f"replayed / fresh starts per quarter {per_quarter(scalars['rollout/replayed_start_success'])} | "
                  f"{per_quarter(scalars['rollout/fresh_start_success'])}")


def stages(paths: list[str]) -> None:
    """Per evaluation: successes, and its failures by the last progress stage reached (``regions``: how many of
    grasped, lifted, aligned, inserted an episode reached)."""
    names = ("none", *STAGE_NAMES[:-1])
    print(f"{'evaluation':<48} {'success':>8}  failures by the last stage reached: " + " / ".join(names))
    for path in paths:
        data = json.load(open(path))
        for policy, result in ([(data["policy"], data)] if "policy" in data else data.items()):
            outcomes = result["episodes"] if isinstance(result["episodes"], list) else result["per_episode"]
            failed = collections.Counter(e["regions"] for e in outcomes if not e["success"])
            n_success = sum(e["success"] for e in outcomes)
            print(f"{policy[:48]:<48} {n_success:>4}/{len(outcomes):<3}  "
                  + " / ".join(f"{failed.get(i, 0):>2}" for i in range(len(names))))


def same_episodes(paths: list[str], command: str) -> list[dict[int, bool]]:
    """Each evaluation's success per reset seed; they must hold the same test episodes."""
    sys.path.insert(0, str(Path(__file__).parent))
    from paired_success import successes

    outcomes = [successes(path) for path in paths]
    if any(o.keys() != outcomes[0].keys() for o in outcomes):
        raise SystemExit(f"{command} needs evaluations of the same test episodes")
    return outcomes


def overlap(paths: list[str]) -> None:
    """Episodes failed by k of the evaluations (k = 0 … n), observed and expected if each evaluation failed its
    episodes independently at its own rate (a Poisson-binomial): a hard core shows as an excess at k = n."""
    outcomes = same_episodes(paths, "overlap")
    failed_by = collections.Counter(sum(not o[e] for o in outcomes) for e in outcomes[0])
    expected = np.array([1.0])  # P(k failures) over the evaluations added so far
    for o in outcomes:
        rate = 1 - sum(o.values()) / len(o)
        expected = np.append(expected * (1 - rate), 0) + np.insert(expected * rate, 0, 0)
    print(f"{len(outcomes[0])} episodes; failures per evaluation: "
          + ", ".join(str(sum(not v for v in o.values())) for o in outcomes))
    print("failed by k of them:   observed   independent")
    for k in range(len(outcomes) + 1):
        print(f"  k = {k:<2}             {failed_by.get(k, 0):>8}   {expected[k] * len(outcomes[0]):>11.1f}")


def start_states(paths: list[str]) -> None:
    """Where on the table the episodes that every evaluation fails start: each test episode's start state rebuilt
    from its reset seed (no policy run), its nut heading binned by 30° and the scripted expert's first wrist turn
    towards its grasp binned by 15° (the demonstrations' choice of turn direction flips at 90°), with the failures
    per evaluation there, and the start's nut yaw error to the peg and end-effector-to-handle distance for the
    episodes failed by none, some and all-but-one or more of the evaluations."""
    from pacact_envs.square_assembly.env import yaw_of
    from pacact_envs.square_assembly.expert import SquareAssemblyExpert

    outcomes = same_episodes(paths, "start-states")
    env = gym.make(ENV_ID, cameras=(), environment_state=True)
    expert = SquareAssemblyExpert(env)
    rows = []  # failed by k; nut heading, |yaw error to the peg|, the expert's turn to its grasp (deg); reach (m)
    for seed in outcomes[0]:
        env.reset(seed=seed)
        expert.reset()
        square = env.unwrapped
        nut_heading = yaw_of(square.nut_rotation)
        grasp_turn = expert._pick_heading(nut_heading + np.pi / 2, period=np.pi) - expert._heading()
        rows.append((sum(not o[seed] for o in outcomes), np.degrees(nut_heading),
                     abs(np.degrees(square.nut_yaw_error())), abs(np.degrees(grasp_turn)),
                     float(np.linalg.norm(square.handle_position[:2] - square.eef_position[:2]))))
    env.close()
    k, heading, yaw_error, turn, reach = np.array(rows).T
    n, hard = len(outcomes), k >= len(outcomes) - 1
    print(f"{len(k)} episodes, {n} evaluations; 'hard': failed by at least {n - 1} of them ({int(hard.sum())})")
    for title, values, edges, note in (("nut heading    ", heading, range(-180, 181, 30), ""),
                                       ("expert's turn  ", turn, range(0, 91, 15),
                                        "   (|wrist turn| to its first grasp, deg)")):
        print(f"{title} episodes  failures per evaluation  hard{note}")
        for low, high in itertools.pairwise(edges):
            inside = (values >= low) & (values < high)
            print(f"[{low:>4}, {high:>4})  {int(inside.sum()):>8}  {k[inside].mean() / n:>23.2f}  "
                  f"{int(hard[inside].sum()):>4}")
    for name, group in (("failed by none", k == 0), ("by some", (k > 0) & ~hard), ("hard", hard)):
        print(f"{name:<15} |yaw error| {yaw_error[group].mean():5.1f} deg, eef-to-handle {reach[group].mean():.3f} m "
              f"({int(group.sum())} episodes)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("what", choices=("failures", "timeline", "trace", "releases", "reward-terms", "rl-mechanism",
                                                   "stages", "overlap", "start-states"))
    parser.add_argument("source", nargs="+", help="a LeRobot checkpoint (failures, timeline, trace, reward-terms) or a "
                        "pacact train log folder (rl-mechanism), then N: validation episodes, or c (control steps per "
                        "chunk) for rl-mechanism; for stages, overlap and start-states, evaluation JSON files")
    parser.add_argument("--until", type=int, help="rl-mechanism: only the first UNTIL chunk steps of each run")
    parser.add_argument("--kl", action="store_true", help="rl-mechanism: also the β1 term's KL to π_old and "
                        "the distance d to the BC per quarter of the updates, the largest approx KL and the mean "
                        "clip fraction")
    args = parser.parse_args()
    if args.what in ("stages", "overlap", "start-states"):
        return {"stages": stages, "overlap": overlap, "start-states": start_states}[args.what](args.source)
    if len(args.source) != 2 or not args.source[1].isdigit():
        parser.error(f"{args.what} takes a source and N, got {args.source}")
    source, n = args.source[0], int(args.source[1])
    torch.set_num_threads(1)
    commands = {"failures": failures, "timeline": timeline, "trace": trace, "releases": releases,
                "reward-terms": reward_terms, "rl-mechanism": rl_mechanism}
    commands[args.what](source, n, *([args.until, args.kl] if args.what == "rl-mechanism" else []))


if __name__ == "__main__":
    main()
