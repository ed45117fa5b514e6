"""Zoo-style YAML parsing, `pacact train` runs (checkpoints, evaluation, resume) and `pacact export`."""

from pathlib import Path

import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import torch
from lerobot.policies.act.modeling_act import ACTPolicy

from pacact_sb3 import PACPPO, ChunkStepWrapper
from pacact_sb3.cli import main
from pacact_sb3.train import latest_checkpoint, train
from pacact_sb3.zoo import ZooConfigError, build_run, parse_overrides

torch.set_num_threads(1)
ENV_ID = "MetalTouch-Contour-v0"
REPO_CONFIGS = Path(__file__).resolve().parents[1] / "zoo_configs"


@pytest.fixture()
def conf(tiny_conf):
    return tiny_conf(n_timesteps=32, n_steps=8, clip_range=0.2,
                     policy_kwargs="dict(log_std_init=-4.0, critic_lr_scale=5.0)")


def test_repo_configs_parse_for_every_env():
    for name in ("pac_ppo.yml", "pac_ppo_cpu.yml"):
        for env_id in ("MetalTouch-Contour-v0", "MetalTouch-Diamond-v0", "MetalTouch-Cross-v0"):
            run = build_run(REPO_CONFIGS / name, env_id, algo_cls=PACPPO)
            paper = name == "pac_ppo.yml"
            chunk, log_std, lr = (8, -5.5, 1e-6) if paper else (10, -2.5, 2e-6)  # cpu: c = c0, see the file
            assert run.wrapper_specs == [("pacact_sb3.ChunkStepWrapper", {"n_action_steps": chunk})]
            assert run.algo_kwargs["beta1"] == 3.0 and run.algo_kwargs["beta2"] == 2.0
            assert run.policy_kwargs["log_std_init"] == log_std
            assert run.policy_kwargs.get("noise_space", "env") == ("env" if paper else "normalized")
            assert run.algo_kwargs.get("normalize_values", False) is not paper
            assert run.algo_kwargs["learning_rate"](1.0) == pytest.approx(lr)
    paper = build_run(REPO_CONFIGS / "pac_ppo.yml", ENV_ID, algo_cls=PACPPO)
    assert paper.n_envs == 16 and paper.env_kwargs["image_size"] == 512
    assert paper.algo_kwargs["learning_rate"](1.0) == pytest.approx(1e-6)


def test_schedules_policy_kwargs_and_wrapper(conf):
    run = build_run(conf, ENV_ID, algo_cls=PACPPO)
    lr = run.algo_kwargs["learning_rate"]
    assert lr(1.0) == pytest.approx(1e-4) and lr(0.5) == pytest.approx(5e-5)  # lin_: linear to 0
    assert run.algo_kwargs["clip_range"](0.3) == pytest.approx(0.2)  # constant
    assert run.policy_kwargs == {"log_std_init": -4.0, "critic_lr_scale": 5.0}
    assert run.n_timesteps == 32 and run.n_envs == 2
    import gymnasium as gym

    env = run.env_wrapper(gym.make(ENV_ID, **run.env_kwargs))
    assert isinstance(env, ChunkStepWrapper) and env.n_action_steps == 4 and env.action_space.shape == (24,)
    env.close()


def test_yaml_wrapper_with_the_old_chunk_size_name_still_loads(conf):
    """``ChunkStepWrapper: chunk_size: 4`` (c before LeRobot's names) still makes the 4-step wrapper, with a
    DeprecationWarning."""
    conf.write_text(conf.read_text().replace("n_action_steps: 4", "chunk_size: 4"))
    run = build_run(conf, ENV_ID, algo_cls=PACPPO)
    import gymnasium as gym

    with pytest.warns(DeprecationWarning, match="n_action_steps"):
        env = run.env_wrapper(gym.make(ENV_ID, **run.env_kwargs))
    assert env.n_action_steps == 4 and env.action_space.shape == (24,)
    env.close()


def test_overrides_are_parsed_like_the_zoo(conf):
    overrides = parse_overrides(["n_epochs:3", "learning_rate:lin_2e-5", "policy_kwargs:dict(log_std_init=-3.0)"])
    assert overrides["n_epochs"] == 3
    run = build_run(conf, ENV_ID, overrides, algo_cls=PACPPO)
    assert run.algo_kwargs["n_epochs"] == 3
    assert run.algo_kwargs["learning_rate"](1.0) == pytest.approx(2e-5)
    assert run.policy_kwargs == {"log_std_init": -3.0}
    with pytest.raises(ValueError, match="key:value"):
        parse_overrides(["n_epochs=3"])


HEAD = "MetalTouch-Contour-v0:\n  n_timesteps: 10\n"


@pytest.mark.parametrize(
    ("yaml_text", "message"),
    [
        (f"{HEAD}  lerning_rate: 0.1\n", r"\[MetalTouch-Contour-v0\] key 'lerning_rate'"),
        (f"{HEAD}  learning_rate: exp_1e-3\n", r"key 'learning_rate'.*unknown schedule"),
        (f"{HEAD}  policy_kwargs: 'dict(oops'\n", r"key 'policy_kwargs'"),
        (f"{HEAD}  env_wrapper: no_such_module.Wrapper\n", r"key 'env_wrapper'.*import"),
        ("MetalTouch-Contour-v0:\n  policy: ACTPolicy\n", r"key 'n_timesteps'.*missing"),
        ("MetalTouch-Cross-v0:\n  n_timesteps: 10\n", r"no section for this env id"),
        ("MetalTouch-Contour-v0: [unclosed\n", r"invalid YAML"),
    ],
)
def test_bad_yaml_names_file_section_and_key(tmp_path, yaml_text, message):
    path = tmp_path / "bad.yml"
    path.write_text(yaml_text)
    with pytest.raises(ZooConfigError, match=message) as err:
        build_run(path, ENV_ID, algo_cls=PACPPO)
    assert str(path) in str(err.value)


def test_train_writes_run_folder_and_exports(conf, state_ckpt, tmp_path):
    final = train(ENV_ID, conf, pretrained=state_ckpt, log_folder=tmp_path / "logs", save_freq=16, eval_freq=24,
                  eval_episodes=1, eval_max_steps=16, progress_bar=False, verbose=0)
    run_dir = final.parent
    assert final.exists() and (run_dir / "config.yml").exists() and (run_dir / "best_model.zip").exists()
    assert latest_checkpoint(run_dir) is not None
    history = np.load(run_dir / "eval" / "evaluations.npz")["history"]
    assert history[:, 0].tolist() == [0, 24]  # the pretrained policy first, then every 24 chunk steps (run ends at 32)
    assert list((run_dir / "tb").rglob("events.out.tfevents*"))
    model = PACPPO.load(final)
    assert model.num_timesteps >= 32

    # a longer run in the same folder continues from the final model, validation history kept
    train(ENV_ID, conf, pretrained=state_ckpt, log_folder=tmp_path / "logs", save_freq=16, eval_freq=24,
          eval_episodes=1, eval_max_steps=16, progress_bar=False, verbose=0, n_timesteps=model.num_timesteps + 32)
    resumed = np.load(run_dir / "eval" / "evaluations.npz")["history"]
    assert np.array_equal(resumed[: len(history)], history)
    assert resumed[len(history):, 0].tolist() == [48]  # the schedule goes on from the last evaluation, not from 32

    out = tmp_path / "exported"
    assert main(["export", "--model", str(final), "--out", str(out)]) == 0
    policy = ACTPolicy.from_pretrained(out)
    assert policy.config.n_action_steps == 4 and not policy.config.use_vae


def test_train_gets_its_envs_and_model_from_rl_zoo3s_experiment_manager(conf, state_ckpt, tmp_path, monkeypatch):
    """The training envs are made by PACExperimentManager's create_envs (its vec-env class, rl-zoo3's
    ``default_vec_env_cls`` hook) and the model trained is the one its setup_experiment returns: new, then loaded
    from the final model to resume; the run folder holds none of rl-zoo3's files."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from pacact_sb3.zoo_train import register

    manager_cls = register()
    envs, models = [], []

    class RecordedVecEnv(DummyVecEnv):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            envs.append(self)

    setup_experiment = manager_cls.setup_experiment

    def recorded_setup_experiment(self):
        model, saved = setup_experiment(self)
        models.append(model)
        return model, saved

    monkeypatch.setattr(manager_cls, "default_vec_env_cls", RecordedVecEnv)
    monkeypatch.setattr(manager_cls, "setup_experiment", recorded_setup_experiment)
    kwargs = dict(pretrained=state_ckpt, log_folder=tmp_path / "logs", params={"n_epochs": 2}, save_freq=0,
                  eval_freq=0, progress_bar=False, verbose=0)
    final = train(ENV_ID, conf, **kwargs)
    run_dir = final.parent
    (env,), (model,) = envs, models
    assert model.env is env and env.num_envs == 2 and model.n_epochs == 2  # -params reached rl-zoo3's reading
    assert model.num_timesteps == 32 and model.tensorboard_log == str(run_dir / "tb")
    assert sorted(p.name for p in run_dir.iterdir()) == ["config.yml", "final_model.zip", "tb"]

    train(ENV_ID, conf, **kwargs, n_timesteps=48)
    assert len(envs) == len(models) == 2 and models[1] is not model and models[1].env is envs[1]
    assert models[1].num_timesteps == 48  # loaded by the manager at 32, continued: num_timesteps not restarted


def test_interrupted_train_resumes_num_timesteps(conf, state_ckpt, tmp_path, monkeypatch):
    calls = {"n": 0}
    original = PACPPO.train

    def interrupt_on_second_update(self):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt  # Ctrl-C in the middle of the run
        original(self)

    monkeypatch.setattr(PACPPO, "train", interrupt_on_second_update)
    kwargs = dict(pretrained=state_ckpt, log_folder=tmp_path / "logs", params={"n_timesteps": 48}, save_freq=0,
                  eval_freq=0, progress_bar=False, verbose=0)
    with pytest.raises(KeyboardInterrupt):
        train(ENV_ID, conf, **kwargs)
    run_dir = tmp_path / "logs" / "pac_ppo" / f"{ENV_ID}_s0"
    saved = latest_checkpoint(run_dir)
    assert saved is not None
    interrupted = PACPPO.load(saved)
    # One rollout = n_envs * n_steps = 16 chunk steps; the interruption came in the second update.
    assert interrupted.num_timesteps == 32 and interrupted._n_updates == 1

    monkeypatch.setattr(PACPPO, "train", original)
    resumed = PACPPO.load(train(ENV_ID, conf, **kwargs))
    assert resumed.num_timesteps == 48  # continued from 32: only the remaining rollout ran
    assert resumed._n_updates == 2


def test_train_rejects_missing_checkpoint(conf, tmp_path):
    with pytest.raises(FileNotFoundError, match="no checkpoint at"):
        train(ENV_ID, conf, pretrained=tmp_path / "nothing", log_folder=tmp_path, progress_bar=False)
