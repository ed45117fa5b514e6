"""The options found by the convergence diagnosis: σ in normalised action units, cut-short chunks, standardised
value targets, the penalty in normalised units, separate critic gradient clipping, the log σ schedule (and the
paper's defaults)."""

import inspect

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import torch
import yaml
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.env_util import make_vec_env
from tiny_act import STATE_ONLY, load_benchmark

from pacact_sb3 import PACPPO, ACTActorCriticPolicy, ChunkStepWrapper
from pacact_sb3.demo import ZOO_CPU
from pacact_sb3.distributions import ChunkCorrelatedGaussian

torch.set_num_threads(1)

ENV_ID = "MetalTouch-Contour-v0"
ACTION_STD = 0.2  # tiny_act.synthetic_stats


def _venv(n_envs=2, n_action_steps=8, max_episode_steps=None):
    env_kwargs = dict(STATE_ONLY, **({"max_episode_steps": max_episode_steps} if max_episode_steps else {}))
    return make_vec_env(ENV_ID, n_envs=n_envs, seed=0, env_kwargs=env_kwargs, wrapper_class=ChunkStepWrapper,
                        wrapper_kwargs=dict(n_action_steps=n_action_steps))


def _model(ckpt, venv=None, policy_kwargs=None, **kwargs):
    kwargs = {"n_steps": 8, "batch_size": 16, "n_epochs": 1, "seed": 0, **kwargs}
    return PACPPO("ACTPolicy", venv or _venv(), policy_kwargs={"pretrained_path": str(ckpt), **(policy_kwargs or {})},
                  **kwargs)


def _collect(model):
    """One rollout; returns what it logged."""
    _, callback = model._setup_learn(model.n_steps * model.n_envs, None)
    callback.on_training_start(locals(), globals())
    model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=model.n_steps)
    return model.logger.name_to_value


def test_paper_defaults_unchanged():
    algo = {k: p.default for k, p in inspect.signature(PACPPO).parameters.items()}
    assert (algo["penalty_space"], algo["normalize_values"], algo["critic_max_grad_norm"]) == ("env", False, None)
    assert algo["log_std_final"] is None  # the paper learns log σ
    assert algo["cut_short"] == "executed"  # the chunk-level MDP's meaning, not a tunable departure
    assert inspect.signature(ACTActorCriticPolicy).parameters["noise_space"].default == "env"
    assert inspect.signature(ACTActorCriticPolicy).parameters["noise_correlation"].default == 0.0
    with open("zoo_configs/pac_ppo.yml") as f:
        paper = yaml.safe_load(f)["MetalTouch-Contour-v0"]
    assert "normalize_values" not in paper and "noise_space" not in paper["policy_kwargs"]
    assert "noise_correlation" not in paper["policy_kwargs"]  # the paper's diagonal Gaussian
    assert "log_std_init=-5.5" in paper["policy_kwargs"] and paper["learning_rate"] == 1e-6
    with open(ZOO_CPU) as f:
        cpu = yaml.safe_load(f)["MetalTouch-Contour-v0"]
    assert "noise_space='normalized'" in cpu["policy_kwargs"] and cpu["normalize_values"] is True
    assert "noise_correlation=0.9" in cpu["policy_kwargs"]  # the measured cpu deviation (README, lead 7)


def test_bad_option_values_are_refused(state_ckpt):
    with pytest.raises(ValueError, match="cut_short"):
        _model(state_ckpt, cut_short="half")
    with pytest.raises(ValueError, match="penalty_space"):
        _model(state_ckpt, penalty_space="rad")
    with pytest.raises(ValueError, match="noise_space"):
        _model(state_ckpt, policy_kwargs=dict(noise_space="joint"))
    with pytest.raises(ValueError, match="noise_correlation"):
        _model(state_ckpt, policy_kwargs=dict(noise_correlation=1.0))


@pytest.mark.parametrize("space, scale", [("env", 1.0), ("normalized", ACTION_STD)])
def test_noise_space_scales_sigma_by_the_action_std(state_ckpt, space, scale):
    model = _model(state_ckpt, policy_kwargs=dict(log_std_init=-3.0, noise_space=space))
    policy = model.policy
    torch.testing.assert_close(policy.action_scale, torch.full((48,), ACTION_STD), atol=1e-6, rtol=1e-6)
    obs = {k: torch.as_tensor(v) for k, v in model.env.reset().items()}
    std = policy.get_distribution(obs).distribution.stddev
    torch.testing.assert_close(std, torch.full_like(std, np.exp(-3.0) * scale), atol=1e-7, rtol=1e-5)


def test_correlated_noise_is_the_ar1_gaussian_it_names():
    """Density, entropy and samples of ChunkCorrelatedGaussian against torch's full-covariance Gaussian."""
    c, d, rho = 5, 3, 0.8
    mean, log_std = torch.randn(4, c * d, dtype=torch.float64), 0.3 * torch.randn(c * d, dtype=torch.float64) - 1
    dist = ChunkCorrelatedGaussian(c * d, d, rho).proba_distribution(mean, log_std)
    corr = rho ** (torch.arange(c)[:, None] - torch.arange(c)[None, :]).abs().double()
    std = log_std.exp()
    full = torch.distributions.MultivariateNormal(mean, torch.kron(corr, torch.eye(d, dtype=torch.float64))
                                                  * std[:, None] * std[None, :])
    actions = torch.randn(4, c * d, dtype=torch.float64)
    torch.testing.assert_close(dist.log_prob(actions), full.log_prob(actions), rtol=1e-5, atol=1e-4)
    torch.testing.assert_close(dist.entropy().expand(4), full.entropy(), rtol=1e-5, atol=1e-4)
    # the first k steps' terms are the marginal density of those steps (a chunk cut short after k)
    k = 2
    marginal = torch.distributions.MultivariateNormal(mean[:, : k * d], full.covariance_matrix[..., : k * d, : k * d])
    torch.testing.assert_close(dist.log_prob_per_step_dim(actions)[:, : k * d].sum(1), marginal.log_prob(
        actions[:, : k * d]), rtol=1e-5, atol=1e-4)
    torch.manual_seed(0)
    samples = dist.proba_distribution(mean[:1].expand(20000, -1), log_std).sample() - mean[:1]
    lag1 = (samples[:, :-d] * samples[:, d:]).mean(0) / (std[:-d] * std[d:])
    assert abs(lag1.mean().item() - rho) < 0.02 and abs(samples.std(0) / std - 1).max() < 0.03
    independent = ChunkCorrelatedGaussian(c * d, d, 0.0).proba_distribution(mean, log_std)
    torch.testing.assert_close(independent.log_prob(actions), DiagGaussianDistribution(c * d).proba_distribution(
        mean, log_std).log_prob(actions))


def test_correlated_noise_trains_saves_and_scores_cut_short_chunks(state_ckpt, tmp_path):
    model = _model(state_ckpt, _venv(max_episode_steps=12), policy_kwargs=dict(noise_correlation=0.9))
    _collect(model)
    policy, buf = model.policy, model.rollout_buffer
    assert isinstance(policy.action_dist, ChunkCorrelatedGaussian)
    obs = {k: torch.as_tensor(v[:, 0]) for k, v in buf.observations.items()}
    actions, steps = torch.as_tensor(buf.actions[:, 0]), torch.as_tensor(buf.chunk_steps[:, 0])
    with torch.no_grad():
        per_dim = policy.get_distribution(obs).log_prob_per_step_dim(actions)
    executed = torch.arange(48) < steps[:, None] * 6
    np.testing.assert_allclose(buf.log_probs[:, 0], (per_dim * executed).sum(1), rtol=1e-5)
    model.train()
    model.save(tmp_path / "m.zip")
    loaded = PACPPO.load(tmp_path / "m.zip", env=_venv())
    assert loaded.policy.noise_correlation == 0.9 and isinstance(loaded.policy.action_dist, ChunkCorrelatedGaussian)


def test_cut_short_chunks_are_scored_over_executed_actions(state_ckpt):
    """Time limit 12 with c = 8: every second chunk runs 4 actions; its log-prob covers 4·6 dims, not 48."""
    def collected(cut_short):  # each model seeded at construction and collected at once: the same samples
        model = _model(state_ckpt, _venv(max_episode_steps=12), cut_short=cut_short)
        with torch.no_grad():  # V(s) = 5 everywhere, so the bootstrap correction is known
            model.policy.critic.value_head[-1].weight.zero_()
            model.policy.critic.value_head[-1].bias.fill_(5.0)
        _collect(model)
        return model

    executed, full = collected("executed"), collected("full")
    steps = executed.rollout_buffer.chunk_steps
    assert set(np.unique(steps)) == {4.0, 8.0} and (steps == 4).sum() == 8  # 2 envs x 4 of 8 chunks
    np.testing.assert_array_equal(steps, full.rollout_buffer.chunk_steps)
    np.testing.assert_array_equal(executed.rollout_buffer.actions, full.rollout_buffer.actions)  # same samples

    policy, buf = executed.policy, executed.rollout_buffer
    obs = {k: torch.as_tensor(v[:, 0]) for k, v in buf.observations.items()}
    actions, chunk_steps = torch.as_tensor(buf.actions[:, 0]), torch.as_tensor(steps[:, 0])
    with torch.no_grad():
        per_dim = policy.get_distribution(obs).distribution.log_prob(actions)
    short = chunk_steps == 4
    np.testing.assert_allclose(buf.log_probs[short.numpy(), 0], per_dim[short, :24].sum(1), rtol=1e-5)
    np.testing.assert_allclose(buf.log_probs[~short.numpy(), 0], per_dim[~short].sum(1), rtol=1e-5)
    np.testing.assert_allclose(full.rollout_buffer.log_probs[:, 0], per_dim.sum(1), rtol=1e-5)
    # the time-limit bootstrap: SB3 adds Γ·V = γ^8·5; a 4-step chunk needs γ^4·5
    diff = buf.rewards - full.rollout_buffer.rewards
    np.testing.assert_allclose(diff[steps == 4], (0.99**4 - 0.99**8) * 5.0, rtol=1e-4)
    np.testing.assert_allclose(diff[steps == 8], 0.0, atol=1e-6)

    sample = next(buf.get(16))  # the samples carry chunk_steps, and train() runs on them
    assert sample.chunk_steps.shape == (16,)
    executed.train()


def test_normalized_values_keep_outputs_and_fit_standardised_targets(state_ckpt, tmp_path):
    model = _model(state_ckpt, normalize_values=True)
    _collect(model)
    buf = model.rollout_buffer
    obs = {k: torch.as_tensor(v[:, 0]) for k, v in buf.observations.items()}
    with torch.no_grad():
        before = model.policy.predict_values(obs)
    model._update_value_normalization()
    with torch.no_grad():
        after = model.policy.predict_values(obs)
    torch.testing.assert_close(after, before, atol=1e-4, rtol=1e-4)  # PopArt: outputs preserved
    assert model.policy.value_std.item() == pytest.approx(buf.returns.std(), rel=0.05)
    assert model.policy.value_mean.item() == pytest.approx(buf.returns.mean(), rel=1e-3, abs=1e-3)
    model.learn(16, reset_num_timesteps=False)
    model.save(tmp_path / "m.zip")
    loaded = PACPPO.load(tmp_path / "m.zip")
    assert loaded.policy.value_std.item() == pytest.approx(model.policy.value_std.item())
    assert loaded.normalize_values and loaded.return_rms.count == model.return_rms.count


def test_penalty_space_normalized_divides_by_the_action_std(state_ckpt):
    penalties = {}
    for space in ("env", "normalized"):
        model = _model(state_ckpt, penalty_space=space)
        with torch.no_grad():  # move the actor's mean by 0.01 normalised units on every dimension
            model.policy.actor.act.action_head.bias.add_(0.01)
        penalties[space] = _collect(model)["rollout/baseline_penalty"]  # the same for every chunk
    env_d = 48 * (0.01 * ACTION_STD) ** 2  # the mean moved by 0.01·std rad on 48 dims
    assert penalties["env"] == pytest.approx(2.0 * env_d, rel=1e-3)
    assert penalties["normalized"] == pytest.approx(2.0 * 48 * 0.01**2, rel=1e-3)


def test_critic_gradients_clipped_separately(state_ckpt):
    model = _model(state_ckpt, critic_max_grad_norm=0.01, max_grad_norm=1e6)
    _collect(model)
    data = next(model.rollout_buffer.get(16))
    values, log_prob, _ = model.policy.evaluate_actions(data.observations, data.actions)
    loss = ((values.flatten() - data.returns) ** 2).mean() - (log_prob * data.advantages).mean()
    loss.backward()
    model._clip_gradients()
    groups = {g["name"]: g["params"] for g in model.policy.optimizer.param_groups}
    norm = lambda params: torch.norm(torch.stack([p.grad.norm() for p in params if p.grad is not None]))  # noqa: E731
    assert norm(groups["critic"]).item() == pytest.approx(0.01, rel=1e-3)
    assert norm(groups["actor"]).item() > 0.01  # untouched by the critic's bound


def test_log_std_schedule_is_set_per_rollout_and_not_learned(state_ckpt, tmp_path):
    """log σ −2 → −4 over the first half of 64 chunk steps (4 rollouts of 16): −2, −3, −4, −4 at the rollouts'
    starts, the samples drawn with it, and train() leaves it where the schedule put it."""
    seen = []

    class AtRolloutStart(BaseCallback):
        def _on_rollout_start(self):
            seen.append(self.model.policy.log_std.detach().clone())

        def _on_step(self):
            return True

    model = _model(state_ckpt, policy_kwargs=dict(log_std_init=-2.0), log_std_final=-4.0, log_std_anneal=0.5,
                   learning_rate=1e-2)
    assert not model.policy.log_std.requires_grad
    model.learn(64, callback=AtRolloutStart())
    assert [round(float(v.mean()), 4) for v in seen] == [-2.0, -3.0, -4.0, -4.0]
    assert all(torch.equal(v, torch.full_like(v, v[0])) for v in seen)
    assert torch.equal(model.policy.log_std, torch.full_like(model.policy.log_std, -4.0))  # not moved by Adam
    buf = model.rollout_buffer  # flattened by train(): the last rollout was scored with σ = e^-4
    obs = {k: torch.as_tensor(v) for k, v in buf.observations.items()}
    with torch.no_grad():
        dist = model.policy.get_distribution(obs)
    assert dist.distribution.stddev.mean().item() == pytest.approx(np.exp(-4.0), rel=1e-5)
    model.save(tmp_path / "m.zip")
    loaded = PACPPO.load(tmp_path / "m.zip")
    assert loaded.log_std_final == -4.0 and loaded.log_std_anneal == 0.5 and not loaded.policy.log_std.requires_grad

    learned = _model(state_ckpt, policy_kwargs=dict(log_std_init=-2.0), learning_rate=1e-2)  # the default: learned
    assert learned.policy.log_std.requires_grad
    learned.learn(32)
    assert not torch.equal(learned.policy.log_std, torch.full_like(learned.policy.log_std, -2.0))
    with pytest.raises(ValueError, match="log_std_anneal"):
        _model(state_ckpt, log_std_final=-4.0, log_std_anneal=0.0)


def test_noise_probe_overrides_one_dimension_and_counts_rescues(state_ckpt):
    probe = load_benchmark("noise_scale")
    env = ChunkStepWrapper(gym.make(ENV_ID, **STATE_ONLY), n_action_steps=8)
    policy = probe.make_policy(str(state_ckpt), env, -2.5, "normalized", 0.9, {5: -0.5})
    per_step = policy.log_std.detach().view(8, -1)
    assert torch.all(per_step[:, 5] == -0.5) and torch.all(per_step[:, :5] == -2.5)
    # 3 seeds, 2 samples each: the mean fails seeds 0 and 1, succeeds on 2
    mean = [{"success": ok} for ok in (False, False, True)]
    sampled = [True, False, False, False, True, False]
    episodes = [{"success": ok, "return": 0.0, "terms": {}, "peak_force": 0.0, "over_limit": 0.0, "steps": 1,
                 "cut_short": 0, "chunks": 1} for ok in sampled]
    row = probe.summarise("test", episodes, mean, samples=2)
    assert (row["wins_over_mean"], row["losses_to_mean"]) == (1, 1)
    assert (row["mean_failures"], row["mean_failures_rescued_by_any"]) == (2, 1)
    assert row["per_seed_success"] == [0.5, 0.0, 0.5]
    assert row["success_on_mean_failures"] == 0.25 and row["success_on_mean_successes"] == 0.5
    # --only-mean-failures: the sampled rows then run on seeds 0 and 1 only, paired with their mean rollouts
    seeds, failed = probe.mean_failures([10, 11, 12], mean)
    assert seeds == [10, 11] and failed == mean[:2]
    row = probe.summarise("failures", episodes[:4], failed, samples=2)
    assert (row["mean_failures"], row["wins_over_mean"], row["losses_to_mean"]) == (2, 1, 0)


def test_gradient_agreement_is_the_whole_rollouts_surrogate_gradient(state_ckpt):
    """benchmarks/gradient_agreement.py: summed over minibatches, the gradient is that of −mean(Â ∇ log π) over the
    whole rollout, its advantages normalised once over it (not per minibatch), on the ACT parameters only."""
    probe = load_benchmark("gradient_agreement")
    model = _model(state_ckpt, batch_size=4)
    _collect(model)
    grad = probe.rollout_gradient(model)

    policy = model.policy
    data = next(model.rollout_buffer.get(None))
    _, log_prob, _ = policy.evaluate_actions(data.observations, data.actions, data.chunk_steps)
    advantages = (data.advantages - data.advantages.mean()) / (data.advantages.std() + 1e-8)
    params = [p for p in policy.actor.parameters() if p.requires_grad]
    expected = torch.cat([g.flatten() for g in torch.autograd.grad(-(advantages * log_prob).mean(), params)])
    assert np.linalg.norm(grad) > 0
    np.testing.assert_allclose(grad, expected.numpy(), rtol=1e-4, atol=1e-7)
    assert all(p.grad is None or not p.grad.any() for p in policy.parameters())  # nothing left for an optimizer
    assert probe.mean_cosine([grad, 2 * grad, -grad]) == pytest.approx(-1 / 3)
