"""Deployed-actor latency, side by side in one process: LeRobot ACT vs the PyTorch actor vs the ONNX fast path.

Same weights (the paper preset's architecture: ResNet-18, 4 × 256 encoder, K = 100, c = 10; random weights, no
download), the same raw observation (two cameras rendered by the env). Rows, per decision, batch 1:

* LeRobot ``predict_action_chunk`` with its processors (backbone once per camera);
* the PyTorch actor (:class:`~pacact_sb3.networks.ACTChunkActor`, what ``pacact eval`` runs for a PAC-ACT zip);
* the same graph in PyTorch with the batch norms folded and both cameras in one backbone call (ablation);
* the ONNX file of ``pacact export --format onnx`` run by ONNX Runtime (the fast path);
* the deployed PyTorch graph in CPU bfloat16 autocast (``pacact eval --bf16``): a separate, labelled option,
  not exact; its max |Δ| is printed beside it.

Latencies are interleaved round-robin so load from other processes hits every row alike; peak RSS is measured
in a fresh process per row (imports, then load + the same decisions on an observation of the same shapes).
Prints a table and writes it as JSON with ``--out``::

    .venv/bin/python benchmarks/bench_deploy.py --image-size 96 512 --threads 2 --out results/speed/deploy.json
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import torch
from bench_core import peak_rss_mb, timed_interleaved

from pacact_sb3.deploy import DeployedActor, export_onnx, onnx_session
from pacact_sb3.lerobot_bridge import load_act_checkpoint, observation_to_batch
from pacact_sb3.metrics import latency_stats
from pacact_sb3.networks import build_actor
from pacact_sb3.pretrain import PRESETS

CAMERAS = ("front", "wrist")
ROWS = ("LeRobot ACT (+processors)", "PyTorch actor", "PyTorch, folded + one backbone call", "ONNX Runtime",
        "PyTorch deployed, bf16 (not exact)")


def make_checkpoint(out: Path, image_size: int) -> Path:
    """The paper preset's ACT for two cameras at ``image_size`` (random weights, plausible statistics)."""
    from lerobot.configs.types import FeatureType, PolicyFeature
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.factory import make_pre_post_processors

    inputs = {"observation.state": PolicyFeature(type=FeatureType.STATE, shape=(6,))}
    for cam in CAMERAS:
        inputs[f"observation.images.{cam}"] = PolicyFeature(type=FeatureType.VISUAL, shape=(3, image_size, image_size))
    config = PRESETS["paper"].act_config(inputs, {"action": PolicyFeature(type=FeatureType.ACTION, shape=(6,))})
    torch.manual_seed(0)
    policy = ACTPolicy(config)
    with torch.no_grad():
        policy.model.action_head.weight.mul_(0.05)
    home = torch.tensor([-0.30236, -1.56885, 2.14481, -2.14676, -1.5708, -1.87316])
    stats = {f"observation.images.{cam}": {"mean": torch.full((3, 1, 1), 0.45), "std": torch.full((3, 1, 1), 0.25)}
             for cam in CAMERAS}
    stats["observation.state"] = stats["action"] = {"mean": home, "std": torch.full((6,), 0.2)}
    pre, post = make_pre_post_processors(config, dataset_stats=stats)
    for obj in (policy, pre, post):
        obj.save_pretrained(out)
    return out


def observation(image_size: int) -> dict[str, np.ndarray]:
    env = gym.make("MetalTouch-Contour-v0", cameras=CAMERAS, image_size=image_size)
    obs, _ = env.reset(seed=0)
    env.close()
    return obs


def decision_functions(ckpt: Path, onnx: Path, obs: dict[str, np.ndarray], rows=ROWS) -> dict:
    """One callable per row, each returning the env-unit chunk (c·d_a,) for ``obs``."""
    fns = {}
    c = int(json.loads((ckpt / "config.json").read_text())["n_action_steps"])
    tensors = {k: torch.as_tensor(v)[None] for k, v in obs.items()}
    if ROWS[0] in rows:
        policy, pre, post = load_act_checkpoint(ckpt)
        fns[ROWS[0]] = lambda: post(policy.predict_action_chunk(pre(observation_to_batch(obs))))[0, :c].reshape(-1)
    if any(row in rows for row in (ROWS[1], ROWS[2], ROWS[4])):
        actor = build_actor(ckpt, c)[0].eval()
        if ROWS[1] in rows:
            fns[ROWS[1]] = lambda: actor(tensors)[0]
        for row, bf16 in ((ROWS[2], False), (ROWS[4], True)):
            if row in rows:
                deployed = DeployedActor(actor, bf16=bf16).eval()
                ordered = [tensors[k] for k in deployed.keys]
                fns[row] = lambda deployed=deployed, ordered=ordered: deployed(*ordered)[0]
    if ROWS[3] in rows:
        session = onnx_session(onnx, threads=torch.get_num_threads())
        feed = {k: v[None] for k, v in obs.items()}
        fns[ROWS[3]] = lambda: session.run(None, feed)[0][0]
    return fns


def row_peak_rss_mb(ckpt: Path, onnx: Path, image_size: int, row: str, decisions: int, threads: int
                ) -> tuple[float, float]:
    """Peak RSS of a fresh process that loads one row's policy and makes ``decisions`` decisions, and the part of
    it the policy adds (over the same process after its imports)."""
    code = (f"import sys; sys.argv = ['bench_deploy.py', '--rss-of', {row!r}, '--ckpt', {str(ckpt)!r}, "
            f"'--onnx', {str(onnx)!r}, '--image-size', '{image_size}', '--decisions', '{decisions}', "
            f"'--threads', '{threads}']; import runpy; runpy.run_path({__file__!r}, run_name='__main__')")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          cwd=Path(__file__).parent)
    before, peak = map(float, done.stdout.strip().splitlines()[-1].split())
    return peak, peak - before


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--image-size", type=int, nargs="+", default=[96])
    parser.add_argument("--threads", type=int, default=2, help="torch and ONNX Runtime intra-op threads")
    parser.add_argument("--decisions", type=int, default=50)
    parser.add_argument("--out", default=None, help="write the figures as JSON here")
    parser.add_argument("--rss-of", default=None, help=argparse.SUPPRESS)  # internal: one row, print peak RSS
    parser.add_argument("--ckpt", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--onnx", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)

    if args.rss_of:  # no env here (its renderer would set the peak): an observation of the same shapes
        size, rng = args.image_size[0], np.random.default_rng(0)
        obs = {"observation.state": rng.normal(-0.5, 0.2, 6).astype(np.float32),
               **{f"observation.images.{cam}": rng.integers(0, 256, (size, size, 3), dtype=np.uint8)
                  for cam in CAMERAS}}
        before = peak_rss_mb()  # interpreter and imports
        fn = decision_functions(Path(args.ckpt), Path(args.onnx), obs, rows=(args.rss_of,))[args.rss_of]
        with torch.inference_mode():
            for _ in range(args.decisions):
                fn()
        print(before, peak_rss_mb())
        return

    report = {"threads": args.threads, "decisions": args.decisions, "architecture": "paper preset (ResNet-18, "
              "4 x 256 encoder, 1 decoder layer, K = 100, c = 10), two cameras", "sizes": {}}
    for size in args.image_size:
        with tempfile.TemporaryDirectory() as tmp:
            ckpt = make_checkpoint(Path(tmp) / "act", size)
            onnx = export_onnx(ckpt, Path(tmp) / "actor.onnx")
            obs = observation(size)
            fns = decision_functions(ckpt, onnx, obs)
            with torch.inference_mode():
                reference = np.asarray(fns[ROWS[1]]())
                errors = {row: float(np.abs(np.asarray(fn()) - reference).max()) for row, fn in fns.items()}
                seconds = timed_interleaved(fns, args.decisions)
            rss = {row: row_peak_rss_mb(ckpt, onnx, size, row, args.decisions, args.threads) for row in ROWS}
        lerobot_ms = latency_stats(seconds[ROWS[0]])["latency_mean_ms"]
        rows = {}
        print(f"\n{size} px, two cameras, {args.threads} threads, {args.decisions} decisions (ms per decision)")
        print(f"   {'':38} {'mean ± std':>14} {'P95':>7} {'P99':>7} {'× LeRobot':>9} {'peak RSS MB':>11} "
              f"{'(policy)':>8} {'max |Δ| vs PyTorch actor':>24}")
        for row in ROWS:
            s = latency_stats(seconds[row])
            rows[row] = {**s, "ratio_to_lerobot": s["latency_mean_ms"] / lerobot_ms, "peak_rss_mb": rss[row][0],
                         "policy_rss_mb": rss[row][1], "max_abs_diff_env_units": errors[row]}
            print(f"   {row:<38} {s['latency_mean_ms']:6.1f} ± {s['latency_std_ms']:5.1f} {s['latency_p95_ms']:7.1f} "
                  f"{s['latency_p99_ms']:7.1f} {rows[row]['ratio_to_lerobot']:9.2f} {rss[row][0]:11.0f} "
                  f"{rss[row][1]:8.0f} {errors[row]:24.1e}")
        report["sizes"][str(size)] = rows
    if args.out:
        from pacact_sb3.evaluation.report import provenance

        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({**report, "provenance": provenance()}, indent=2))


if __name__ == "__main__":
    main()
