"""PACPPO: Γ = γ^c, batched baseline penalty, KL term, tiny learn() on Metal Touch, save/load, export."""

import inspect
import json
import zipfile

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure
from stable_baselines3.common.save_util import load_from_zip_file, save_to_zip_file
from tiny_act import STATE_ONLY, make_tiny_checkpoint

from pacact_sb3 import PACPPO, ChunkStepWrapper, ReplayFailedStarts
from pacact_sb3.lerobot_bridge import load_act_checkpoint, observation_to_batch
from pacact_sb3.pac_ppo import kl_k3

# One thread: on a shared 2-core machine, 2 OpenMP threads competing with other jobs ran ~30x slower.
torch.set_num_threads(1)

IMAGES = dict(cameras=("front",), image_size=32)
ENV_ID = "MetalTouch-Contour-v0"


@pytest.fixture(scope="module")
def img_ckpt(tmp_path_factory):
    return str(make_tiny_checkpoint(tmp_path_factory.mktemp("ckpt") / "img"))


def _venv(n_envs=2, n_action_steps=8, env_kwargs=STATE_ONLY):
    return make_vec_env(ENV_ID, n_envs=n_envs, seed=0, env_kwargs=env_kwargs, wrapper_class=ChunkStepWrapper,
                        wrapper_kwargs=dict(n_action_steps=n_action_steps))


def _model(ckpt, venv=None, **kwargs):
    kwargs = {"n_steps": 16, "n_epochs": 2, "seed": 0, **kwargs}
    policy_kwargs = {"pretrained_path": str(ckpt), **kwargs.pop("policy_kwargs", {})}
    return PACPPO("ACTPolicy", venv or _venv(), policy_kwargs=policy_kwargs, **kwargs)


def _collect(model, callback=None):
    """One rollout; returns what it logged."""
    _, callback = model._setup_learn(model.n_steps * model.n_envs, callback)
    callback.on_training_start(locals(), globals())
    model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=model.n_steps)
    return model.logger.name_to_value


def test_gamma_is_gamma_to_the_c_and_defaults(state_ckpt):
    model = _model(state_ckpt)
    assert model.gamma == pytest.approx(0.99**8) and model.rollout_buffer.gamma == pytest.approx(0.99**8)
    assert (model.clip_range(1), model.ent_coef, model.n_epochs, model.batch_size) == (0.2, 0.001, 2, 32)
    defaults = {k: p.default for k, p in inspect.signature(PACPPO).parameters.items()}
    paper = dict(learning_rate=1e-6, batch_size=32, n_epochs=8, gamma=0.99, gae_lambda=0.95, clip_range=0.2,
                 ent_coef=0.001, beta1=3.0, beta2=2.0)
    assert {k: defaults[k] for k in paper} == paper
    assert _model(state_ckpt, _venv(n_action_steps=4)).gamma == pytest.approx(0.99**4)
    with pytest.raises(ValueError, match="ChunkStepWrapper"):
        PACPPO("ACTPolicy", make_vec_env(ENV_ID, n_envs=1, env_kwargs=STATE_ONLY),
               policy_kwargs=dict(pretrained_path=str(state_ckpt)))


def test_penalty_zero_at_construction_and_kl_term(state_ckpt):
    model = _model(state_ckpt, batch_size=32)
    logged = _collect(model)
    assert model.baseline_actor is not None
    assert logged["rollout/baseline_penalty"] < 1e-9  # actor mean == frozen baseline at construction (d ≥ 0)
    data = next(model.rollout_buffer.get(32))
    _, log_prob, _ = model.policy.evaluate_actions(data.observations, data.actions)
    assert kl_k3(log_prob, data.old_log_prob).mean().item() == pytest.approx(0.0, abs=1e-5)
    model.train()  # one PPO update moves θ away from θ_old
    _, log_prob, _ = model.policy.evaluate_actions(data.observations, data.actions)
    kl = kl_k3(log_prob, data.old_log_prob).mean()
    assert kl.item() > 1e-6
    model.policy.optimizer.zero_grad()
    kl.backward()
    assert model.policy.actor.act.action_head.weight.grad.abs().sum() > 0


def test_learn_on_metal_touch_logs(state_ckpt, tmp_path):
    model = _model(state_ckpt, n_steps=16, batch_size=32)
    model.set_logger(configure(str(tmp_path), ["csv", "tensorboard"]))
    before = model.policy.actor.act.action_head.weight.detach().clone()
    model.learn(total_timesteps=256)  # 256 chunks x 8 = 2048 control steps
    assert model.num_timesteps == 256
    assert not torch.equal(before, model.policy.actor.act.action_head.weight)
    header = (tmp_path / "progress.csv").read_text().splitlines()[0].split(",")
    for key in ("train/policy_gradient_loss", "train/value_loss", "train/kl", "train/kl_penalty",
                "train/clip_fraction", "train/log_std", "rollout/baseline_penalty", "rollout/env_reward",
                "rollout/force_max_peak_force", "rollout/baseline_time_share"):
        assert key in header, key
    assert list(tmp_path.glob("events.out.tfevents*"))


def test_rollout_logs_the_replayed_starts(state_ckpt):
    venv = make_vec_env(ENV_ID, n_envs=2, seed=0, env_kwargs={**STATE_ONLY, "max_episode_steps": 16},
                        wrapper_class=lambda env: ChunkStepWrapper(ReplayFailedStarts(env, replay_prob=1.0), 8))
    logged = _collect(_model(state_ckpt, venv))  # 16 chunks of 8 steps per env: 8 failed 16-step episodes each
    assert logged["rollout/replayed_share"] == pytest.approx(7 / 8)  # all but each env's first start are replays
    assert logged["rollout/replayed_start_success"] == 0.0 and logged["rollout/fresh_start_success"] == 0.0


def test_critic_warmup_freezes_actor_then_releases_it(state_ckpt):
    model = _model(state_ckpt, n_steps=16, batch_size=32, critic_warmup_steps=64)
    actor_params = lambda: [*model.policy.actor.parameters(), model.policy.log_std]  # noqa: E731
    actor = [p.detach().clone() for p in actor_params()]
    critic = [p.detach().clone() for p in model.policy.critic.parameters()]
    head = model.policy.actor.act.action_head.weight.detach().clone()
    model.learn(total_timesteps=64)  # two rollouts of 2 envs x 16 chunks, both inside the warm-up
    assert all(torch.equal(a, p) for a, p in zip(actor, actor_params(), strict=True))
    assert not all(torch.equal(c, p) for c, p in zip(critic, model.policy.critic.parameters(), strict=True))
    model.learn(total_timesteps=32, reset_num_timesteps=False)  # past the warm-up: PPO moves the actor
    assert not torch.equal(head, model.policy.actor.act.action_head.weight)


class SeenSteps(BaseCallback):
    """The rewards and infos of each chunk step, as a user callback sees them."""

    def _on_training_start(self) -> None:
        self.steps = []

    def _on_step(self) -> bool:
        self.steps.append((self.locals["rewards"].copy(), [dict(info) for info in self.locals["infos"]]))
        return True


def test_baseline_penalty_is_eq9_with_the_policy_mean(state_ckpt):
    """r' = R_env − β2·‖μ_θ(s) − μ_base(s)‖², in the rewards the buffer and the callbacks get."""
    model = _model(state_ckpt, n_steps=8)
    with torch.no_grad():  # μ_θ moves by 0.01 normalised units = 0.01·0.2 rad on all 48 dims (action std 0.2)
        model.policy.actor.act.action_head.bias.add_(0.01)
    seen = SeenSteps()
    logged = _collect(model, seen)
    d = 48 * (0.01 * 0.2) ** 2
    assert logged["rollout/baseline_d_env"] == pytest.approx(d, rel=1e-3)
    assert logged["rollout/baseline_penalty"] == pytest.approx(2.0 * d, rel=1e-3)
    for step, (rewards, infos) in enumerate(seen.steps):
        penalty = np.array([info["baseline_penalty"] for info in infos])
        np.testing.assert_allclose(penalty, 2.0 * d, rtol=1e-3)
        expected = np.array([info["env_reward"] for info in infos]) - penalty
        np.testing.assert_allclose(rewards, expected, rtol=1e-6, atol=1e-7)
        np.testing.assert_array_equal(model.rollout_buffer.rewards[step], rewards)  # no time-out in 8 chunks

    off = _model(state_ckpt, n_steps=8, beta2=0.0)  # β2 = 0: no baseline built, rewards are R_env
    seen = SeenSteps()
    assert _collect(off, seen)["rollout/baseline_penalty"] == 0.0 and off.baseline_actor is None
    rewards, infos = seen.steps[0]
    np.testing.assert_array_equal(rewards, np.array([info["env_reward"] for info in infos], dtype=rewards.dtype))


def test_save_load_both_ways_and_export(img_ckpt, tmp_path):
    model = _model(img_ckpt, _venv(env_kwargs=IMAGES), n_steps=4, batch_size=8, n_epochs=1)
    model.learn(total_timesteps=8)
    with torch.no_grad():  # make the fine-tuned actor clearly differ from the checkpoint
        model.policy.actor.act.action_head.bias.add_(0.01)
    model.save(tmp_path / "model.zip")
    with zipfile.ZipFile(tmp_path / "model.zip") as archive:
        assert "baseline_actor" not in json.loads(archive.read("data"))
    env = gym.make(ENV_ID, **IMAGES)
    obs, _ = env.reset(seed=5)
    expected, _ = model.predict(obs, deterministic=True)
    for cls in (PACPPO, PPO):
        loaded = cls.load(tmp_path / "model.zip")
        np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], expected, atol=1e-6)
    loaded = PACPPO.load(tmp_path / "model.zip", env=_venv(env_kwargs=IMAGES))
    loaded.learn(8)  # the baseline is rebuilt from the stored checkpoint path
    with torch.no_grad():
        ref = loaded.baseline_actor({k: torch.as_tensor(v)[None] for k, v in obs.items()})[0].numpy()
        pol, pre, post = load_act_checkpoint(img_ckpt)
        chunk = post(pol.predict_action_chunk(pre(observation_to_batch(obs))))[0, :8].reshape(-1).numpy()
    np.testing.assert_allclose(ref, chunk, atol=1e-6)

    out = model.export_lerobot(tmp_path / "export")
    policy, pre, post = load_act_checkpoint(out)
    assert not policy.config.use_vae and policy.config.n_action_steps == 8
    with torch.no_grad():
        chunk = post(policy.predict_action_chunk(pre(observation_to_batch(obs))))[0, :8].reshape(-1).numpy()
    np.testing.assert_allclose(chunk, expected, atol=1e-5)
    replanning = model.export_lerobot(tmp_path / "export_c2", n_action_steps=2)
    policy, pre, post = load_act_checkpoint(replanning)
    assert policy.config.n_action_steps == 2  # the same weights, two actions per chunk before replanning
    with torch.no_grad():
        chunk = post(policy.predict_action_chunk(pre(observation_to_batch(obs))))[0, :8].reshape(-1).numpy()
    np.testing.assert_allclose(chunk, expected, atol=1e-5)
    with pytest.raises(ValueError, match="n_action_steps must be in"):
        model.export_lerobot(tmp_path / "export_bad", n_action_steps=policy.config.chunk_size + 1)
    assert not (tmp_path / "export_bad").exists()
    env.close()


def test_zip_saved_with_the_old_chunk_size_name_loads(state_ckpt, tmp_path):
    """A zip written before LeRobot's names (c as ``chunk_size`` in the policy kwargs and on the model) loads with
    PACPPO and PPO, predicts the same, and is saved again under the new name."""
    model = _model(state_ckpt, n_steps=4, batch_size=8, n_epochs=1)
    model.save(tmp_path / "new.zip")
    data, params, _ = load_from_zip_file(tmp_path / "new.zip")
    data["policy_kwargs"]["chunk_size"] = data["policy_kwargs"].pop("n_action_steps")
    data["chunk_size"] = data.pop("n_action_steps")
    save_to_zip_file(tmp_path / "old.zip", data=data, params=params)
    env = gym.make(ENV_ID, **STATE_ONLY)
    obs, _ = env.reset(seed=3)
    expected, _ = model.predict(obs, deterministic=True)
    for cls in (PACPPO, PPO):
        with pytest.warns(DeprecationWarning, match="n_action_steps"):
            loaded = cls.load(tmp_path / "old.zip")
        assert loaded.policy.n_action_steps == 8
        np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], expected)
    with pytest.warns(DeprecationWarning):
        loaded = PACPPO.load(tmp_path / "old.zip", env=_venv())
    assert loaded.n_action_steps == 8 and "chunk_size" not in loaded.__dict__
    loaded.save(tmp_path / "resaved.zip")
    data, _, _ = load_from_zip_file(tmp_path / "resaved.zip")
    assert "chunk_size" not in data and "chunk_size" not in data["policy_kwargs"]
    assert data["policy_kwargs"]["n_action_steps"] == 8
    env.close()


@pytest.mark.parametrize("policy_kwargs", [dict(critic="flat_decoder"), dict(keep_cvae=True)])
def test_ablations_learn(state_ckpt, policy_kwargs):
    model = _model(state_ckpt, n_steps=8, batch_size=16, n_epochs=1, policy_kwargs=policy_kwargs)
    model.learn(total_timesteps=16)
    assert model.num_timesteps == 16


def test_sb3_runner_queues_chunks(state_ckpt, tmp_path):
    from pacact_sb3.evaluation.rollout import evaluate
    from pacact_sb3.evaluation.runners import SB3Runner

    model = _model(state_ckpt, n_steps=8, batch_size=16)
    model.save(tmp_path / "m.zip")
    runner = SB3Runner(tmp_path / "m.zip")
    assert runner.env_kwargs() == {"cameras": (), "environment_state": True}
    env = gym.make(ENV_ID, **STATE_ONLY)
    obs, _ = env.reset(seed=0)
    expected = model.predict(obs, deterministic=True)[0].reshape(8, 6)
    steps = [runner.act(obs) for _ in range(9)]
    assert [d for _, d in steps] == [True] + [False] * 7 + [True]
    np.testing.assert_allclose(np.stack([a for a, _ in steps[:8]]), expected, atol=1e-6)
    # a training horizon in env_kwargs (the Square zoo section's max_episode_steps) does not cut the evaluation
    result = evaluate(runner, ENV_ID, seeds=[0], episodes=1, max_steps=40, env_kwargs={"max_episode_steps": 16},
                      progress=False)
    assert len(result.episodes) == 1 and len(result.decision_seconds) == 5  # 40 steps / c=8
    env.close()


def test_sb3_runner_samples_chunks_at_the_learnt_sigma(state_ckpt, tmp_path):
    from pacact_sb3.evaluation.runners import SB3Runner, load_runner

    model = _model(state_ckpt, n_steps=8, batch_size=16, policy_kwargs=dict(log_std_init=-3.0))
    model.save(tmp_path / "m.zip")
    env = gym.make(ENV_ID, **STATE_ONLY)
    obs, _ = env.reset(seed=0)
    mean = model.predict(obs, deterministic=True)[0]

    def chunks(runner, n=40):
        out = []
        for _ in range(n):
            runner.reset()
            out.append(np.concatenate([runner.act(obs)[0] for _ in range(8)]))
        return np.stack(out)

    sampled = chunks(SB3Runner(tmp_path / "m.zip", stochastic=True, seed=1))
    assert SB3Runner(model, stochastic=True).name == "pacppo (sampled)"
    np.testing.assert_allclose((sampled - mean).std(0).mean(), np.exp(-3.0), rtol=0.2)  # σ = e^-3 in env units
    np.testing.assert_array_equal(sampled, chunks(SB3Runner(tmp_path / "m.zip", stochastic=True, seed=1)))
    assert not np.array_equal(sampled, chunks(SB3Runner(tmp_path / "m.zip", stochastic=True, seed=2)))
    np.testing.assert_allclose(chunks(SB3Runner(tmp_path / "m.zip"), n=1)[0], mean, atol=1e-6)
    with pytest.raises(ValueError, match="need a PAC-ACT .zip"):
        load_runner(state_ckpt, stochastic=True)
    env.close()
