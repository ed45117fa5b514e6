"""Refactor check (issue 16, Eq. (9) and naming): fixed-seed PACPPO figures that a pure refactor leaves identical.

Two short ``PACPPO.learn()`` runs on the tests' tiny state-only checkpoint (Metal Touch Contour, one thread):

* ``c7``: c = 7 executed actions (512 is no multiple of 7, so time-limit truncations cut chunks short and the
  γ^k bootstrap and the executed-only log-prob run), learning rate 1e-4 so the actor leaves the baseline and
  the Eq. (9) penalty is non-zero, paper's env-unit penalty;
* ``c8n``: c = 8 with the convergence options (penalty in normalised units, standardised values, separate
  critic clipping, σ in normalised units, a log σ schedule);
* ``img``: c = 8 on a checkpoint with a 32 px camera (image normalisation, backbone, the frozen baseline's
  TorchScript backbone).

Each prints, per rollout, the logged rollout/train figures and checksums of the rollout buffer (rewards after
the penalty, returns, advantages, log-probs, chunk steps), then a checksum of the final parameters, a
deterministic evaluation episode (reward sum, steps), and a save/load round trip. Run it on two commits and
``diff`` the outputs::

    PYTHONPATH=.:envs OMP_NUM_THREADS=1 python benchmarks/refactor_check_eq9.py [ZIP ...] > after.txt

(each ``ZIP``, e.g. a ``runs/**/final_model.zip`` of an earlier version, is loaded first: parameters and a
deterministic action on a seeded observation).

It builds the wrapper with positional c (``ChunkStepWrapper(env, 7)``), which every version accepts.
"""

from __future__ import annotations

import hashlib
import sys
import tempfile
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import KVWriter, Logger

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from tiny_act import make_tiny_checkpoint  # noqa: E402

import pacact_sb3  # noqa: E402,F401
from pacact_sb3 import PACPPO, ChunkStepWrapper  # noqa: E402

ENV_ID = "MetalTouch-Contour-v0"
STATE_ONLY = dict(cameras=(), environment_state=True)
# wall-clock figures, not part of the behaviour
SKIP = ("time/", "rollout/baseline_time_share", "train/learning_rate")


def digest(array) -> str:
    """sum (float64, 10 significant digits) and the first 12 hex digits of a sha256 of the float32 bytes."""
    a = np.ascontiguousarray(np.asarray(array, dtype=np.float32))
    return f"{float(a.astype(np.float64).sum()):.10g}/{hashlib.sha256(a.tobytes()).hexdigest()[:12]}"


class Printer(KVWriter):
    """Logger output that prints every recorded figure of an iteration, sorted by key, full precision."""

    def write(self, key_values, key_excluded, step=0) -> None:
        for key in sorted(key_values):
            if not key.startswith(SKIP):
                print(f"    {key} = {key_values[key]!r}")

    def close(self) -> None:
        pass


class BufferDigest(BaseCallback):
    """Checksums of the rollout buffer at the end of each rollout (after GAE)."""

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        buf = self.model.rollout_buffer
        print(f"  rollout at {self.model.num_timesteps}: rewards {digest(buf.rewards)} returns {digest(buf.returns)} "
              f"advantages {digest(buf.advantages)} log_probs {digest(buf.log_probs)} "
              f"chunk_steps {digest(buf.chunk_steps)}")


def parameters_digest(model: PACPPO) -> str:
    state = model.policy.state_dict()
    return digest(np.concatenate([state[k].detach().reshape(-1).numpy() for k in sorted(state)]))


def run(name: str, ckpt: str, c: int, total: int, env_kwargs: dict = STATE_ONLY, **kwargs) -> None:
    print(f"== {name}: c={c}, {total} chunk steps, {env_kwargs}, {kwargs}")
    torch.manual_seed(0)
    policy_kwargs = {"pretrained_path": ckpt, **kwargs.pop("policy_kwargs", {})}
    venv = make_vec_env(ENV_ID, n_envs=2, seed=0, env_kwargs=env_kwargs,
                        wrapper_class=lambda env: ChunkStepWrapper(env, c))
    model = PACPPO("ACTPolicy", venv, n_steps=32, batch_size=32, n_epochs=2, seed=0, policy_kwargs=policy_kwargs,
                   **kwargs)
    model.set_logger(Logger(None, [Printer()]))
    model.learn(total_timesteps=total, callback=BufferDigest())
    print(f"  final parameters {parameters_digest(model)}")

    env = ChunkStepWrapper(gym.make(ENV_ID, **env_kwargs), c)
    obs, _ = env.reset(seed=123)
    reward, steps, done = 0.0, 0, False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, r, terminated, truncated, info = env.step(action)
        reward, steps, done = reward + r, steps + info["chunk_steps"], terminated or truncated
    print(f"  deterministic eval (seed 123): reward {reward!r}, control steps {steps}, "
          f"success {bool(info.get('is_success'))}, last action {digest(action)}")
    with tempfile.TemporaryDirectory() as tmp:
        model.save(Path(tmp) / "m.zip")
        loaded = PACPPO.load(Path(tmp) / "m.zip")
        gap = np.abs(loaded.predict(obs, deterministic=True)[0] - model.predict(obs, deterministic=True)[0]).max()
        print(f"  reloaded parameters {parameters_digest(loaded)}, largest action gap {gap:.3g}")
    env.close()
    venv.close()


def saved_model(path: str) -> None:
    """A zip written by an earlier version: its parameters and a deterministic action on a seeded observation."""
    model = PACPPO.load(path)
    space = model.observation_space
    space.seed(0)
    obs = space.sample()
    print(f"== {path}\n  parameters {parameters_digest(model)}, "
          f"action {digest(model.predict(obs, deterministic=True)[0])}")


def main() -> None:
    torch.set_num_threads(1)
    warnings.simplefilter("ignore", DeprecationWarning)  # an old keyword, if renamed, must not change the figures
    for path in sys.argv[1:]:  # saved models to load, e.g. runs/**/final_model.zip
        saved_model(path)
    with tempfile.TemporaryDirectory() as tmp:
        ckpt = str(make_tiny_checkpoint(Path(tmp) / "state", cameras=(), environment_state=True))
        run("c7", ckpt, 7, 320, learning_rate=1e-4)
        run("c8n", ckpt, 8, 192, learning_rate=1e-4, penalty_space="normalized", normalize_values=True,
            critic_max_grad_norm=0.5, log_std_final=-4.0,
            policy_kwargs=dict(noise_space="normalized", log_std_init=-2.5))
        image_ckpt = str(make_tiny_checkpoint(Path(tmp) / "image"))
        run("img", image_ckpt, 8, 128, env_kwargs=dict(cameras=("front",), image_size=32), learning_rate=1e-4)


if __name__ == "__main__":
    main()
