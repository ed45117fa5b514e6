"""rl-baselines3-zoo itself with ``pac_ppo`` registered (``python -m pacact_sb3.zoo_train``): the repository's
zoo files through its ExperimentManager, the ``-optimize`` sampler, one tiny experiment, ``enjoy``."""

import argparse
import inspect
from pathlib import Path

import gymnasium as gym
import numpy as np
import optuna
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import torch
from tiny_act import STATE_ONLY, make_tiny_checkpoint, tiny_zoo_yaml

from pacact_sb3 import PACPPO, ChunkStepWrapper
from pacact_sb3.zoo_train import ALGO, main, register, sample_pac_ppo_params

torch.set_num_threads(1)
ENV_ID = "MetalTouch-Contour-v0"
REPO_CONFIGS = Path(__file__).resolve().parents[1] / "zoo_configs"
TINY = dict(beta1=3.0, beta2=2.0, normalize_values=True, cut_short="executed",
            policy_kwargs="dict(log_std_init=-4.0, critic_lr_scale=5.0)")


def _pacppo_parameters() -> set[str]:
    names = set()
    for cls in inspect.getmro(PACPPO):
        if "__init__" in vars(cls):
            names |= set(inspect.signature(cls.__init__).parameters)
    return names - {"self", "args", "kwargs", "env"}


@pytest.mark.parametrize("name", ["pac_ppo.yml", "pac_ppo_cpu.yml"])
@pytest.mark.parametrize("env_id", ["MetalTouch-Contour-v0", "MetalTouch-Diamond-v0", "MetalTouch-Cross-v0",
                                    "SquareAssembly-v0"])
def test_repo_configs_pass_rl_zoo3_unchanged(name, env_id, tmp_path, capsys):
    manager = register()(argparse.Namespace(), ALGO, env_id, str(tmp_path), config=str(REPO_CONFIGS / name))
    hyperparams, saved = manager.read_hyperparameters()
    kwargs, wrapper, callbacks, vec_wrapper = manager._preprocess_hyperparams(hyperparams)
    assert set(kwargs) <= _pacppo_parameters()  # beta1, beta2, normalize_values, cut_short ... reach PACPPO
    assert kwargs["policy"] == "ACTPolicy" and "ACTPolicy" in PACPPO.policy_aliases
    assert isinstance(kwargs["policy_kwargs"], dict) and "log_std_init" in kwargs["policy_kwargs"]
    assert kwargs["learning_rate"](1.0) == pytest.approx(float(saved["learning_rate"]))
    assert manager.n_envs == saved["n_envs"] and manager.n_timesteps == int(saved["n_timesteps"])
    assert manager.eval_env_kwargs == manager.env_kwargs == saved["env_kwargs"]  # evaluation on the trained env
    assert callbacks == [] and vec_wrapper is None
    c = saved["env_wrapper"][0]["pacact_sb3.ChunkStepWrapper"]["n_action_steps"]

    class Inner(gym.Env):  # the wrapper is built as rl-zoo3 builds it, on a stand-in env (no MuJoCo here)
        observation_space = gym.spaces.Box(-1.0, 1.0, (3,))
        action_space = gym.spaces.Box(-1.0, 1.0, (2,))

    wrapped = wrapper(Inner())
    assert isinstance(wrapped, ChunkStepWrapper) and wrapped.n_action_steps == c


def test_sampler_gives_valid_pac_ppo_kwargs():
    trial = optuna.trial.FixedTrial({"log_std_init": -5.5, "learning_rate": 1e-6, "beta1": 3.0, "beta2": 2.0,
                                     "n_epochs": 4})
    sampled = sample_pac_ppo_params(trial, n_actions=60, n_envs=4, additional_args={})
    assert sampled == {"policy_kwargs": {"log_std_init": -5.5}, "learning_rate": 1e-6, "beta1": 3.0, "beta2": 2.0,
                       "n_epochs": 4}
    assert set(sampled) <= _pacppo_parameters()
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER

    assert HYPERPARAMS_SAMPLER[ALGO] is sample_pac_ppo_params
    assert HYPERPARAMS_CONVERTER[ALGO](trial.params) == sampled  # --trial-id loads a study's trial back


def test_one_experiment_through_rl_zoo3_then_enjoy(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    make_tiny_checkpoint(tmp_path / "act", **STATE_ONLY)
    (tmp_path / "tiny.yml").write_text(tiny_zoo_yaml(**TINY))
    main(["--algo", ALGO, "--env", ENV_ID, "-conf", "tiny.yml", "--pretrained", "act", "-f", "logs", "--seed", "0",
          "--eval-freq", "8", "--eval-episodes", "1", "--save-freq", "8", "--verbose", "0"])
    run = tmp_path / "logs" / ALGO / f"{ENV_ID}_1"
    for name in (f"{ENV_ID}.zip", "best_model.zip", "rl_model_8_steps.zip", "rl_model_16_steps.zip",
                 "evaluations.npz", f"{ENV_ID}/config.yml", f"{ENV_ID}/args.yml"):
        assert (run / name).exists(), name
    assert str((tmp_path / "act").absolute()) in (run / ENV_ID / "config.yml").read_text()  # --pretrained recorded

    model = PACPPO.load(run / f"{ENV_ID}.zip")
    assert model.num_timesteps == 16 and model.beta1 == 3.0 and model.normalize_values
    env = ChunkStepWrapper(gym.make(ENV_ID, cameras=(), environment_state=True), n_action_steps=4)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    env.close()
    assert action.shape == (24,) and np.isfinite(action).all()

    capsys.readouterr()
    main(["enjoy", "--algo", ALGO, "--env", ENV_ID, "-f", "logs", "--no-render", "-n", "5", "--deterministic"])
    assert f"Loading {Path('logs') / ALGO / f'{ENV_ID}_1' / f'{ENV_ID}.zip'}" in capsys.readouterr().out
    main(["record_video", "--algo", ALGO, "--env", ENV_ID, "-f", "logs", "-n", "4", "--deterministic", "-o", "videos"])
    (video,) = (tmp_path / "videos").glob("*.mp4")
    assert video.stat().st_size > 1000


def test_pacact_train_reads_the_file_through_rl_zoo3(tmp_path):
    from rl_zoo3.utils import SimpleLinearSchedule

    from pacact_sb3.zoo import build_run

    path = tmp_path / "tiny.yml"
    path.write_text(tiny_zoo_yaml(**TINY, clip_range_vf=None))
    run = build_run(path, ENV_ID, {"n_epochs": 3}, algo_cls=PACPPO)
    assert isinstance(run.algo_kwargs["learning_rate"], SimpleLinearSchedule)  # rl-zoo3's own schedule object
    assert run.algo_kwargs["learning_rate"](0.5) == pytest.approx(5e-5) and run.algo_kwargs["n_epochs"] == 3
    assert run.algo_kwargs["clip_range_vf"] is None  # PPO's "no value clipping" (rl-zoo3 alone refuses None)
    assert run.policy_kwargs == {"log_std_init": -4.0, "critic_lr_scale": 5.0} and run.policy == "ACTPolicy"
    assert run.env_kwargs == {"cameras": [], "environment_state": True} and run.n_timesteps == 16
