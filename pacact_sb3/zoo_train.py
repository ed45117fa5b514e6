"""rl-baselines3-zoo's own ``train`` / ``enjoy`` / ``record_video`` with PAC-ACT registered as ``pac_ppo``.

rl-zoo3 has no plugin mechanism for an algorithm (its ``--algo`` choices are fixed from ``ALGOS`` before
``--gym-packages`` are imported), so this module follows upstream's ``train_sbx.py``: it adds ``PACPPO`` to
``rl_zoo3.ALGOS`` (the dict ``rl_zoo3.train``, ``rl_zoo3.exp_manager`` and ``rl_zoo3.enjoy`` read), a
``pac_ppo`` sampler to ``HYPERPARAMS_SAMPLER`` for ``-optimize``, and then calls rl-zoo3 itself::

    python -m pacact_sb3.zoo_train --algo pac_ppo --env MetalTouch-Contour-v0 \\
        -conf zoo_configs/pac_ppo_cpu.yml --pretrained runs/contour/act -f logs/ --seed 0
    python -m pacact_sb3.zoo_train enjoy --algo pac_ppo --env MetalTouch-Contour-v0 -f logs/ --no-render
    python -m pacact_sb3.zoo_train record_video --algo pac_ppo --env MetalTouch-Contour-v0 -f logs/

Every other flag is rl-zoo3's (``-params``, ``--eval-freq``, ``--save-freq``, ``-optimize``, ``-i``, ...).
``--pretrained CKPT`` is ours: it is removed from the command line and written into the section's
``policy_kwargs`` as ``pretrained_path`` (absolute), so the saved ``config.yml`` records it. Without it the
YAML's ``policy_kwargs`` must name ``pretrained_path`` itself. Importing :mod:`pacact_envs` here registers the env
ids, so ``--gym-packages`` is not needed. ``pacact train`` (:func:`pacact_sb3.train.train`) runs the same
``PACExperimentManager`` (:func:`register`), with its own run folder (``run_folder``).
"""

from __future__ import annotations

import argparse
import functools
import os
import runpy
import sys
from collections.abc import Callable, Sequence
from typing import Any

import optuna
import pacact_envs  # noqa: F401  (registers the env ids)

from .configs import packaged_config, resolve_config
from .lerobot_bridge import check_rendering, resolve_checkpoint
from .pac_ppo import PACPPO

ALGO = "pac_ppo"
SCRIPTS = ("train", "enjoy", "record_video")


def sample_pac_ppo_params(trial: optuna.Trial, n_actions: int = 0, n_envs: int = 1,
                          additional_args: dict | None = None) -> dict[str, Any]:
    """rl-zoo3 sampler for ``-optimize``: what matters for post-training a pretrained ACT.

    log σ spans the paper's -5.5 (env units), the cpu preset's -2.5 (normalised units) and the measured -8
    (see README, exploration noise); β1 and β2 span a decade either side of the paper's 3 and 2. The other
    hyperparameters stay as the YAML has them. ``policy_kwargs`` holds only ``log_std_init``: the rest of the
    section's ``policy_kwargs`` (``pretrained_path`` ...) is kept, see :meth:`PACExperimentManager.objective`.

    :param trial: the optuna trial.
    :param n_actions: action dimension (unused; rl-zoo3's sampler signature).
    :param n_envs: number of envs (unused).
    :param additional_args: rl-zoo3's extra arguments (unused).
    :return: keyword arguments for :class:`PACPPO`.
    """
    return convert_pac_ppo_params({
        "log_std_init": trial.suggest_float("log_std_init", -8.0, -2.0),
        "learning_rate": trial.suggest_float("learning_rate", 1e-7, 1e-4, log=True),
        "beta1": trial.suggest_float("beta1", 0.3, 30.0, log=True),
        "beta2": trial.suggest_float("beta2", 0.2, 20.0, log=True),
        "n_epochs": trial.suggest_categorical("n_epochs", [1, 2, 4, 8]),
    })


def convert_pac_ppo_params(sampled_params: dict[str, Any]) -> dict[str, Any]:
    """A trial's parameters as :class:`PACPPO` keyword arguments (rl-zoo3's ``HYPERPARAMS_CONVERTER``).

    :param sampled_params: ``trial.params`` of a ``pac_ppo`` study.
    """
    params = dict(sampled_params)
    return {"policy_kwargs": {"log_std_init": params.pop("log_std_init")}, **params}


def _policy_kwargs(value: Any) -> dict[str, Any]:
    """A section's ``policy_kwargs`` (a Python-dict string, as rl-zoo3 writes it, or a mapping) as a dict."""
    if value is None:
        return {}
    if isinstance(value, str):
        value = eval(value, {"dict": dict, "list": list, "tuple": tuple})  # noqa: S307 (rl-zoo3 semantics)
    if not isinstance(value, dict):
        raise ValueError(f"policy_kwargs must be a mapping, got {value!r}")
    return dict(value)


def _experiment_manager() -> type:
    from rl_zoo3.exp_manager import ExperimentManager
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_SAMPLER

    class PACExperimentManager(ExperimentManager):
        """rl-zoo3's ExperimentManager, plus ``--pretrained``, a sampler that keeps ``policy_kwargs`` and, for
        ``pacact train``, its run folder.

        :param run_folder: ``pacact train``'s run folder (``<log_folder>/<algo>/<env_id>_s<seed>/``, which a rerun
            resumes) instead of rl-zoo3's ``<env_id>_<n>/``: models, tensorboard logs (``tb/``) and the config
            that :func:`pacact_sb3.train.train` writes itself go there, and no rl-zoo3 files. None: rl-zoo3's.
        """

        pretrained: str | None = None  # set from --pretrained by main()

        def __init__(self, *args: Any, run_folder: str | os.PathLike | None = None, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.run_folder = None if run_folder is None else os.fspath(run_folder)
            if self.run_folder is not None:
                # pacact train resumes a run from its own folder, so it names it, not rl-zoo3's next run id
                self.save_path = self.params_path = self.run_folder
                self.tensorboard_log = os.path.join(self.run_folder, "tb")  # not <tensorboard_log>/<env_id>

        def read_hyperparameters(self) -> tuple[dict[str, Any], dict[str, Any]]:
            hyperparams, saved = super().read_hyperparameters()
            if self.algo == ALGO and "policy" not in hyperparams:
                # pac_ppo has one policy, so a section may leave it out; rl-zoo3 needs it to build the model
                hyperparams["policy"] = saved["policy"] = "ACTPolicy"
            if self.algo == ALGO and self.pretrained is not None:
                folder = resolve_checkpoint(self.pretrained).absolute()
                check_rendering(folder, hyperparams.get("env_kwargs") or {})
                kwargs = {**_policy_kwargs(hyperparams.get("policy_kwargs")), "pretrained_path": str(folder)}
                hyperparams["policy_kwargs"] = saved["policy_kwargs"] = repr(kwargs)  # the zoo's string form
            return hyperparams, saved

        def _preprocess_hyperparams(self, hyperparams: dict[str, Any]) -> tuple:
            # clip_range_vf: null is PPO's "no value clipping"; rl-zoo3 2.9.2 refuses None as a schedule.
            unset = [key for key in ("clip_range_vf",) if key in hyperparams and hyperparams[key] is None]
            processed = super()._preprocess_hyperparams({k: v for k, v in hyperparams.items() if k not in unset})
            processed[0].update(dict.fromkeys(unset))
            if self._eval_env_kwargs_args is None:
                # rl-zoo3 2.9.2 gives the evaluation env the command line's env kwargs only: without
                # --eval-env-kwargs it would evaluate on the env's defaults, not the section's env_kwargs.
                self.eval_env_kwargs = self.env_kwargs
            return processed

        def create_envs(self, n_envs: int, eval_env: bool = False, no_log: bool = False) -> Any:
            # pacact train's run folder holds no Monitor files: episode statistics go to tb/, as they always did
            return super().create_envs(n_envs, eval_env=eval_env, no_log=no_log or self.run_folder is not None)

        def _save_config(self, saved_hyperparams: dict[str, Any]) -> None:
            # pacact train writes the run's config.yml itself, before any env exists: a resume compares against it
            if self.run_folder is None:
                super()._save_config(saved_hyperparams)

        def objective(self, trial: optuna.Trial) -> float:
            # rl-zoo3 replaces the section's policy_kwargs with the sampled ones; merge them instead, so that
            # pretrained_path, noise_space, critic_lr_scale... survive a trial.
            sampler, base = HYPERPARAMS_SAMPLER[self.algo], dict(self._hyperparams.get("policy_kwargs") or {})

            def merged(*args: Any) -> dict[str, Any]:
                sampled = sampler(*args)
                if "policy_kwargs" in sampled:
                    sampled["policy_kwargs"] = {**base, **sampled["policy_kwargs"]}
                return sampled

            HYPERPARAMS_SAMPLER[self.algo] = merged
            try:
                return super().objective(trial)
            finally:
                HYPERPARAMS_SAMPLER[self.algo] = sampler

    return PACExperimentManager


def register() -> type:
    """Make ``pac_ppo`` an rl-zoo3 algorithm (``ALGOS``, sampler, converter); return the ExperimentManager
    subclass that :func:`main` puts in ``rl_zoo3.train``. Idempotent."""
    import rl_zoo3
    import rl_zoo3.exp_manager
    import rl_zoo3.train
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER

    rl_zoo3.ALGOS[ALGO] = PACPPO
    rl_zoo3.train.ALGOS = rl_zoo3.exp_manager.ALGOS = rl_zoo3.ALGOS  # one dict, as train_sbx.py does
    HYPERPARAMS_SAMPLER[ALGO] = sample_pac_ppo_params
    HYPERPARAMS_CONVERTER[ALGO] = convert_pac_ppo_params
    if not hasattr(rl_zoo3.train, "PACExperimentManager"):
        rl_zoo3.train.PACExperimentManager = _experiment_manager()
    return rl_zoo3.train.PACExperimentManager


def _train_argv(argv: list[str]) -> tuple[list[str], str | None]:
    """Remove ``--pretrained`` from rl-zoo3's train arguments; find ``-conf`` files that ship with the package
    (``zoo_configs/<name>`` outside the repository) and default ``-conf`` to the shipped ``pac_ppo.yml``."""
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--pretrained", default=None)
    parser.add_argument("-conf", "--conf-file", default=None)
    parser.add_argument("--algo", default=ALGO)  # pac_ppo unless told
    known, rest = parser.parse_known_args(argv)
    if known.conf_file is not None:
        rest += ["-conf", str(resolve_config(known.conf_file))]
    elif known.algo == ALGO:
        rest += ["-conf", str(packaged_config("pac_ppo.yml"))]
    return [*rest, "--algo", known.algo], known.pretrained


def _create_test_env(original: Callable[..., Any], env_id: str, hyperparams: dict[str, Any] | None = None,
                     env_kwargs: dict[str, Any] | None = None, **kwargs: Any) -> Any:
    """rl-zoo3's ``create_test_env`` with the run's ``config.yml`` env_kwargs under the command line's:
    ``record_video`` 2.9.2 reads env kwargs from ``args.yml`` only (``enjoy`` reads both), so it would record
    the env's defaults (Metal Touch: two cameras) instead of what the model was trained on."""
    hyperparams = dict(hyperparams or {})
    env_kwargs = {**(hyperparams.pop("env_kwargs", None) or {}), **(env_kwargs or {})}
    return original(env_id, hyperparams=hyperparams, env_kwargs=env_kwargs, **kwargs)


def main(argv: Sequence[str] | None = None) -> None:
    """``[train|enjoy|record_video] ARGS``: rl-zoo3's script of that name (``train`` when omitted) with
    ``pac_ppo`` registered.

    :param argv: the arguments (default ``sys.argv[1:]``).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    script = argv.pop(0) if argv and argv[0] in SCRIPTS else "train"
    manager = register()
    program = f"{sys.argv[0]} {script}"
    if script == "record_video":
        import rl_zoo3.utils

        saved, sys.argv = sys.argv, [program, *argv]
        saved_create = rl_zoo3.utils.create_test_env
        rl_zoo3.utils.create_test_env = functools.partial(_create_test_env, saved_create)
        try:
            runpy.run_module("rl_zoo3.record_video", run_name="__main__")  # a script, not a function
        finally:
            sys.argv, rl_zoo3.utils.create_test_env = saved, saved_create
        return
    import rl_zoo3.enjoy
    import rl_zoo3.train

    if script == "train":
        argv, manager.pretrained = _train_argv(argv)
    saved, sys.argv = sys.argv, [program, *argv]
    saved_manager, rl_zoo3.train.ExperimentManager = rl_zoo3.train.ExperimentManager, manager
    try:
        (rl_zoo3.train.train if script == "train" else rl_zoo3.enjoy.enjoy)()
    finally:
        sys.argv, rl_zoo3.train.ExperimentManager = saved, saved_manager
        manager.pretrained = None


if __name__ == "__main__":
    main()
