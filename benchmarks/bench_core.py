"""PAC-ACT core speed, side by side in one run (a script that prints figures, not a test).

1. Deterministic actor latency per decision: SB3 ``model.predict(obs, deterministic=True)`` and the bare actor
   vs LeRobot's ``predict_action_chunk`` (with its processors) on the same weights, plus where the time goes
   (ResNet backbone / transformer encoder+decoder).
2. Share of rollout time spent in the baseline penalty of Eq. (9), batched across envs inside PACPPO's rollout
   (policy mean, Algorithm 1), against a rollout without it (β2 = 0).
3. Env (control) steps per second of a short PACPPO training run.

Random-weight ACT (no download). Example (the cpu-sized figures in the README)::

    HF_HUB_OFFLINE=1 .venv/bin/python benchmarks/bench_core.py --image-size 96 --cameras front wrist
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import torch
from stable_baselines3.common.env_util import make_vec_env

from pacact_sb3 import PACPPO, ChunkStepWrapper
from pacact_sb3.lerobot_bridge import load_act_checkpoint, observation_to_batch
from pacact_sb3.metrics import latency_stats


def make_checkpoint(out: Path, args) -> Path:
    from lerobot.configs.types import FeatureType, PolicyFeature
    from lerobot.policies.act.configuration_act import ACTConfig
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.factory import make_pre_post_processors

    s = args.image_size
    inputs = {"observation.state": PolicyFeature(type=FeatureType.STATE, shape=(6,))}
    for cam in args.cameras:
        inputs[f"observation.images.{cam}"] = PolicyFeature(type=FeatureType.VISUAL, shape=(3, s, s))
    if not args.cameras:
        inputs["observation.environment_state"] = PolicyFeature(type=FeatureType.ENV, shape=(3,))
    config = ACTConfig(input_features=inputs, output_features={"action": PolicyFeature(FeatureType.ACTION, (6,))},
                       device="cpu", chunk_size=args.K, n_action_steps=args.K, dim_model=args.dim_model,
                       dim_feedforward=args.dim_feedforward, n_encoder_layers=4, pretrained_backbone_weights=None)
    policy = ACTPolicy(config)
    with torch.no_grad():
        policy.model.action_head.weight.mul_(0.05)
    image_stats = {"mean": torch.full((3, 1, 1), 0.45), "std": torch.full((3, 1, 1), 0.25)}
    stats = {k: image_stats for k in inputs if "images" in k}
    home = torch.tensor([-0.30236, -1.56885, 2.14481, -2.14676, -1.5708, -1.87316])
    stats["observation.state"] = stats["action"] = {"mean": home, "std": torch.full((6,), 0.2)}
    pre, post = make_pre_post_processors(config, dataset_stats=stats)
    for obj in (policy, pre, post):
        obj.save_pretrained(out)
    return out


def peak_rss_mb() -> float:
    """This process's peak RSS in MB (``VmHWM`` from /proc: unlike ``ru_maxrss`` it is not inherited from the
    parent across fork + exec)."""
    line = next(x for x in Path("/proc/self/status").read_text().splitlines() if x.startswith("VmHWM:"))
    return int(line.split()[1]) / 1024


def timed_interleaved(fns: dict, n: int) -> dict[str, list[float]]:
    """Time each function n times, round-robin, so load from other processes hits all of them alike."""
    for fn in fns.values():
        fn()
    out: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(n):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            out[name].append(time.perf_counter() - t0)
    return out


def venv(args):
    env_kwargs = dict(cameras=tuple(args.cameras), image_size=args.image_size, environment_state=not args.cameras)
    return make_vec_env("MetalTouch-Contour-v0", n_envs=args.n_envs, seed=0, env_kwargs=env_kwargs,
                        wrapper_class=ChunkStepWrapper, wrapper_kwargs=dict(n_action_steps=args.c))


def rollout_seconds(model: PACPPO) -> tuple[float, float]:
    _, callback = model._setup_learn(model.n_steps * model.n_envs, None)
    callback.on_training_start(locals(), globals())
    t0 = time.perf_counter()
    model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=model.n_steps)
    return time.perf_counter() - t0, model.logger.name_to_value["rollout/baseline_time_share"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--image-size", type=int, default=96)
    parser.add_argument("--cameras", nargs="*", default=["front", "wrist"])
    parser.add_argument("--dim-model", type=int, default=256)
    parser.add_argument("--dim-feedforward", type=int, default=1024)
    parser.add_argument("--K", type=int, default=100, help="ACT chunk size")
    parser.add_argument("--c", type=int, default=8, help="executed chunk length")
    parser.add_argument("--n-envs", type=int, default=4)
    parser.add_argument("--n-steps", type=int, default=8, help="chunk steps per env per rollout")
    parser.add_argument("--decisions", type=int, default=30)
    parser.add_argument("--train-iterations", type=int, default=2)
    parser.add_argument("--threads", type=int, default=None,
                        help="torch threads (1 avoids OpenMP oversubscription when other jobs share the cores)")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    print(f"torch threads {torch.get_num_threads()}, cameras {args.cameras} @ {args.image_size}px, "
          f"dim {args.dim_model}, ff {args.dim_feedforward}, K {args.K}, c {args.c}, n_envs {args.n_envs}")

    with tempfile.TemporaryDirectory() as tmp:
        ckpt = str(make_checkpoint(Path(tmp) / "act", args))
        # ------------------------------------------------------------------------------- 1. latency
        model = PACPPO("ACTPolicy", venv(args), n_steps=args.n_steps, batch_size=args.n_envs * args.n_steps // 2,
                       n_epochs=1, policy_kwargs=dict(pretrained_path=ckpt), seed=0)
        env = gym.make("MetalTouch-Contour-v0", cameras=tuple(args.cameras), image_size=args.image_size,
                       environment_state=not args.cameras)
        obs, _ = env.reset(seed=0)
        policy, pre, post = load_act_checkpoint(ckpt)
        raw = {k: torch.as_tensor(v)[None] for k, v in obs.items()}
        with torch.inference_mode():
            lerobot = lambda: post(policy.predict_action_chunk(pre(observation_to_batch(obs))))  # noqa: E731
            fns = {
                "LeRobot predict_action_chunk (+processors)": lerobot,
                "PACPPO model.predict(deterministic=True)": lambda: model.predict(obs, deterministic=True),
                "ACTChunkActor forward (no SB3 wrapping)": lambda: model.policy.actor(raw),
            }
            if args.cameras:
                batch = model.policy.actor.inputs(raw)
                backbone = model.policy.actor.act.backbone
                images = batch["observation.images"]
                fns["  of which ResNet backbone (all cameras)"] = lambda: [backbone(i) for i in images]
            rows = timed_interleaved(fns, args.decisions)
            same = np.abs(model.predict(obs, deterministic=True)[0] - lerobot()[0, : args.c].reshape(-1).numpy())
        print("\n1. deterministic decision latency, batch 1 (ms)   mean    p95")
        for name, seconds in rows.items():
            s = latency_stats(seconds)
            print(f"   {name:<46} {s['latency_mean_ms']:6.1f} {s['latency_p95_ms']:6.1f}")
        print(f"   max |SB3 - LeRobot| over the chunk: {same.max():.2e} rad")
        env.close()

        # -------------------------------------------------------------------- 2. baseline penalty
        batched, batched_share = rollout_seconds(model)
        no_penalty = PACPPO("ACTPolicy", venv(args), n_steps=args.n_steps, n_epochs=1, beta2=0.0,
                            batch_size=args.n_envs * args.n_steps // 2, policy_kwargs=dict(pretrained_path=ckpt))
        plain, _ = rollout_seconds(no_penalty)
        chunks = args.n_envs * args.n_steps
        print(f"\n2. rollout of {chunks} chunks ({chunks * args.c} control steps), seconds")
        print(f"   no penalty                      {plain:7.2f}")
        print(f"   batched in PACPPO               {batched:7.2f}   baseline share {batched_share:5.1%}")

        # ------------------------------------------------------------------------- 3. training speed
        total = args.train_iterations * chunks
        t0 = time.perf_counter()
        model.learn(total_timesteps=total)
        elapsed = time.perf_counter() - t0
        print(f"\n3. PACPPO.learn: {total} chunks = {total * args.c} control steps in {elapsed:.1f} s -> "
              f"{total * args.c / elapsed:.1f} env steps/s (n_epochs=1, batch {model.batch_size})")
        for m in (model, no_penalty):
            m.env.close()  # close renderers explicitly (EGL errors at exit otherwise)


if __name__ == "__main__":
    main()
