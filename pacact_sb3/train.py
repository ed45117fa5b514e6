"""Zoo-style PAC-ACT training runs, a thin layer over rl-zoo3's ExperimentManager: the YAML section is checked
(:func:`pacact_sb3.zoo.build_run`, each problem named by file, section and key), then rl-zoo3's ExperimentManager
(the ``pac_ppo`` one of :mod:`pacact_sb3.zoo_train`) reads it, creates the vectorised training envs and the
model (new, or loaded to resume) -> PACPPO.learn with SB3's CheckpointCallback and :class:`ForceEvalCallback`.
What this module adds to rl-zoo3: ``--pretrained`` checked before anything is written, the run folder below, resume
(rl-zoo3's ``learn`` restarts ``num_timesteps``), the force-statistics evaluation and a checkpoint on Ctrl-C.

Run folder (``<log_folder>/<algo>/<env_id>_s<seed>/``)::

    config.yml              the hyperparameters used (after -params overrides) and the command's arguments
    tb/                     tensorboard logs (PPO losses, KL, log σ, baseline penalty, force statistics)
    checkpoints/            rl_model_<steps>_steps.zip every --save-freq chunk steps (SB3 CheckpointCallback)
    eval/                   evaluations.npz from the periodic evaluation
    best_model.zip          best periodic evaluation
    final_model.zip         the model after n_timesteps

Starting the same command again resumes from the newest readable model of the run (a checkpoint, or the final
model when ``-n`` asks for more steps): ``num_timesteps`` continues and only the remaining steps run; a finished
run says so and changes nothing; hyperparameters that differ from the ones the run started with are refused,
naming them. An interrupted run (Ctrl-C) saves a checkpoint before it exits. Models are saved atomically.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import re
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import yaml
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

from .configs import resolve_config
from .evaluation.rollout import evaluate
from .evaluation.runners import SB3Runner
from .lerobot_bridge import check_rendering, resolve_checkpoint
from .metrics import VALIDATION_SEED, force_safety_stats, task_metrics
from .pac_ppo import PACPPO
from .zoo import build_run
from .zoo_train import _policy_kwargs, register

ALGOS = {"pac_ppo": PACPPO}


class ForceEvalCallback(BaseCallback):
    """At step 0 and every ``eval_freq`` chunk steps: deterministic episodes through :func:`evaluate`, logging
    success, completion and force statistics (``eval/*``) and saving ``best_model.zip`` on a new best success
    rate (so it is the pretrained policy unless training beat it on these episodes).

    :param env_id: gymnasium id to evaluate on.
    :param eval_freq: chunk steps (summed over envs) between evaluations.
    :param n_episodes: deterministic episodes per evaluation.
    :param env_kwargs: env constructor arguments (as in training).
    :param save_path: run folder, for ``best_model.zip`` and ``eval/evaluations.npz``.
    """

    def __init__(self, env_id: str, eval_freq: int, n_episodes: int, env_kwargs: dict, save_path: Path,
                 max_steps: int | None, seed: int = VALIDATION_SEED) -> None:
        super().__init__()
        self.env_id, self.eval_freq, self.n_episodes = env_id, eval_freq, n_episodes
        self.env_kwargs, self.save_path, self.max_steps, self.seed = env_kwargs, save_path, max_steps, seed
        self.best_success = -1.0
        self.history: list[tuple[int, float, float]] = []
        self._last_eval = 0

    def _on_training_start(self) -> None:
        saved = self.save_path / "eval" / "evaluations.npz"
        if saved.exists():  # resumed: the best so far stays the bar a new best_model.zip must beat
            self.history = [tuple(row) for row in np.load(saved)["history"].tolist()]
            self.best_success = max(success for _, success, _ in self.history)
        # a resumed run continues the schedule: eval_freq after its last evaluation (else the grid below its step)
        grid = self.num_timesteps // self.eval_freq * self.eval_freq
        self._last_eval = int(self.history[-1][0]) if self.history else grid
        if not saved.exists() and self.num_timesteps == 0:
            self.run_evaluation()  # step 0: the pretrained policy is the first candidate for best_model.zip

    def _on_step(self) -> bool:
        if self.num_timesteps - self._last_eval >= self.eval_freq:
            self._last_eval = self.num_timesteps
            self.run_evaluation()
        return True

    def run_evaluation(self) -> dict[str, float]:
        result = evaluate(SB3Runner(self.model, name="eval"), self.env_id, seeds=[self.seed],
                          episodes=self.n_episodes, max_steps=self.max_steps, env_kwargs=self.env_kwargs,
                          progress=False)
        metrics = {**task_metrics(result.episodes, result.max_steps),
                   **force_safety_stats([e.forces for e in result.episodes], [e.success for e in result.episodes])}
        for key, value in metrics.items():
            self.logger.record(f"eval/{key}", value)
        self.history.append((self.num_timesteps, metrics["success_rate"], metrics["completion_steps"]))
        (self.save_path / "eval").mkdir(parents=True, exist_ok=True)
        np.savez(self.save_path / "eval" / "evaluations.npz", history=np.array(self.history))
        if metrics["success_rate"] > self.best_success:
            self.best_success = metrics["success_rate"]
            self.model.save(self.save_path / "best_model.zip")
        return metrics


def checkpoint_steps(path: Path) -> int | None:
    """The chunk steps of a CheckpointCallback file ``rl_model_<steps>_steps.zip`` (None for other names)."""
    match = re.fullmatch(r"rl_model_(\d+)_steps\.zip", path.name)
    return int(match.group(1)) if match else None


def saved_steps(path: Path) -> int | None:
    """``num_timesteps`` of a saved model, read from its zip; None if the file is not a readable SB3 zip."""
    try:
        with zipfile.ZipFile(path) as archive:
            if archive.testzip() is not None:
                return None
            return int(json.loads(archive.read("data"))["num_timesteps"])
    except (OSError, zipfile.BadZipFile, KeyError, ValueError):
        return None


def latest_checkpoint(run_dir: Path) -> Path | None:
    """The newest readable ``rl_model_<steps>_steps.zip`` in ``run_dir/checkpoints`` (by step count); newer
    unreadable ones (truncated by a kill) are skipped with a warning."""
    found = sorted(((steps, path) for path in (run_dir / "checkpoints").glob("rl_model_*_steps.zip")
                    if (steps := checkpoint_steps(path)) is not None), reverse=True)
    for _, path in found:
        if saved_steps(path) is not None:
            return path
        warnings.warn(f"{path} is unreadable (truncated?): skipped", stacklevel=2)
    return None


def resume_point(run_dir: Path) -> tuple[Path | None, int]:
    """The model a rerun continues from, and its chunk steps: the newest readable checkpoint, or the final model
    if that is newer; ``(None, 0)`` for a new run."""
    checkpoint, final = latest_checkpoint(run_dir), run_dir / "final_model.zip"  # the checkpoint is read already
    candidates = [(checkpoint_steps(checkpoint), checkpoint)] if checkpoint is not None else []
    if final.exists() and (steps := saved_steps(final)) is not None:
        candidates.append((steps, final))
    if not candidates:
        return None, 0
    steps, path = max(candidates)
    return path, steps


def _recorded(run) -> dict[str, Any]:
    """The section's hyperparameters as ``config.yml`` records them (values it cannot write, as their repr)."""
    return {k: (v if isinstance(v, int | float | str | bool | list | dict) else repr(v)) for k, v in run.raw.items()}


def _check_same_hyperparameters(run_dir: Path, hyperparams: dict[str, Any]) -> None:
    """Refuse to resume a run with other hyperparameters than it started with (``n_timesteps`` may change).

    :raises ValueError: naming every key that differs, with both values.
    """
    saved = yaml.safe_load((run_dir / "config.yml").read_text()).get("hyperparams", {})
    keys = sorted((set(saved) | set(hyperparams)) - {"n_timesteps"})

    def value(config: dict[str, Any], key: str) -> Any:  # the zoo writes policy_kwargs as a string, -params a dict
        return _policy_kwargs(config[key]) if key == "policy_kwargs" and key in config else config.get(key)

    changed = [f"{k}: {saved.get(k)!r} -> {hyperparams.get(k)!r}" for k in keys
               if value(saved, k) != value(hyperparams, k)]
    if changed:
        raise ValueError(f"{run_dir} was started with other hyperparameters ({'; '.join(changed)}): resume it "
                         "with the same -conf/-params, or start a new run (another -f or --seed)")


def train(
    env_id: str,
    conf: str | Path,
    pretrained: str | Path | None = None,
    log_folder: str | Path = "logs",
    algo: str = "pac_ppo",
    seed: int = 0,
    params: dict[str, Any] | None = None,
    n_timesteps: int | None = None,
    save_freq: int = 1000,
    eval_freq: int = 2000,
    eval_episodes: int = 10,
    eval_max_steps: int | None = None,
    device: str = "cpu",
    progress_bar: bool = True,
    verbose: int = 1,
) -> Path:
    """Run (or resume) one zoo-style training; return the final model's path.

    :param conf: zoo YAML file; its ``env_id`` section is used.
    :param pretrained: LeRobot ACT checkpoint (or ``lerobot-train`` output folder); sets
        ``policy_kwargs["pretrained_path"]``.
    :param params: overrides of the section's keys (``-params key:value``).
    :param n_timesteps: override of the section's ``n_timesteps`` (chunk steps).
    :param save_freq: chunk steps (summed over envs) between checkpoints; 0 disables.
    :param eval_freq: chunk steps (summed over envs) between evaluations; 0 disables.
    :param eval_max_steps: step limit of those evaluations (default: Metal Touch 600, else the env's horizon).
    """
    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}; available: {sorted(ALGOS)}")
    algo_cls = ALGOS[algo]
    if n_timesteps is not None and (isinstance(n_timesteps, bool) or not isinstance(n_timesteps, int)
                                    or n_timesteps < 1):
        raise ValueError(f"n_timesteps (-n) must be a positive number of chunk steps, got {n_timesteps!r}")
    run = build_run(conf, env_id, params, algo_cls=algo_cls)
    if pretrained is not None:  # checked before anything is written; the manager puts it in policy_kwargs
        pretrained = resolve_checkpoint(pretrained)  # also lerobot-train's output_dir / checkpoints/<step>
        check_rendering(pretrained, run.env_kwargs)
    elif "pretrained_path" not in run.policy_kwargs and "act_config" not in run.policy_kwargs:
        raise ValueError(f"{conf} [{env_id}]: no pretrained ACT: pass --pretrained CKPT or set policy_kwargs "
                         "pretrained_path")
    total = int(n_timesteps or run.n_timesteps)
    if total < 1:
        raise ValueError(f"{conf} [{env_id}]: n_timesteps must be a positive number of chunk steps, got {total}")
    run_dir = Path(log_folder) / algo / f"{env_id}_s{seed}"
    final = run_dir / "final_model.zip"
    checkpoint, done = resume_point(run_dir)
    hyperparams = _recorded(run)
    if checkpoint is not None and (run_dir / "config.yml").exists():
        _check_same_hyperparameters(run_dir, hyperparams)
    if checkpoint == final and done >= total:
        print(f"{run_dir} is finished ({done} chunk steps): nothing to do; pass -n N > {done} to train further")
        return final
    run_dir.mkdir(parents=True, exist_ok=True)
    args = {"env_id": env_id, "conf": str(conf), "pretrained": str(pretrained), "seed": seed, "n_timesteps": total,
            "algo": algo}
    (run_dir / "config.yml").write_text(yaml.safe_dump({"hyperparams": hyperparams, "args": args}, sort_keys=True))

    # rl-zoo3 makes the envs and the model (rl_zoo3.train's setup_experiment); its own checkpoints and
    # evaluation are off: CheckpointCallback and ForceEvalCallback below write into the run folder's layout.
    manager = register()(argparse.Namespace(**args), algo, env_id, str(log_folder),
                         hyperparams={**(params or {}), "n_timesteps": total}, config=str(resolve_config(conf)),
                         eval_freq=0, save_freq=0, trained_agent=str(checkpoint or ""), seed=seed, device=device,
                         verbose=verbose, show_progress=progress_bar, run_folder=run_dir)
    manager.pretrained = None if pretrained is None else str(pretrained)
    with contextlib.nullcontext() if verbose else contextlib.redirect_stdout(io.StringIO()):  # rl-zoo3 prints
        model, _ = manager.setup_experiment()
    if checkpoint is not None and verbose:
        print(f"resuming from {checkpoint} at {model.num_timesteps} chunk steps")
    remaining = total - model.num_timesteps
    callbacks: list[BaseCallback] = list(manager.callbacks)  # rl-zoo3's progress bar
    if save_freq > 0:
        callbacks.append(CheckpointCallback(max(save_freq // manager.n_envs, 1), str(run_dir / "checkpoints")))
    if eval_freq > 0:
        callbacks.append(ForceEvalCallback(env_id, eval_freq, eval_episodes, manager.eval_env_kwargs, run_dir,
                                           eval_max_steps))
    try:
        if remaining > 0:  # not manager.learn: it would restart num_timesteps and swallow Ctrl-C
            model.learn(remaining, callback=callbacks, reset_num_timesteps=False, tb_log_name="PACPPO")
    except KeyboardInterrupt:
        (run_dir / "checkpoints").mkdir(exist_ok=True)
        path = run_dir / "checkpoints" / f"rl_model_{model.num_timesteps}_steps.zip"
        model.save(path)
        print(f"interrupted: saved {path}; run the same command to resume")
        raise
    finally:
        model.env.close()
    model.save(final)
    return final
