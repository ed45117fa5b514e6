"""ACTActorCriticPolicy: equals LeRobot at construction, weights untouched, log σ, lrs, ablations, errors."""

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import torch
from lerobot.policies.act.modeling_act import ACTPolicy
from stable_baselines3.common.vec_env import DummyVecEnv, VecTransposeImage
from tiny_act import make_tiny_checkpoint, synthetic_stats, tiny_act_config

from pacact_sb3 import ACTActorCriticPolicy, ChunkStepWrapper
from pacact_sb3.lerobot_bridge import load_act_checkpoint, observation_to_batch
from pacact_sb3.networks import ACTInputs, encode_observation, find_normalizers

# One thread: on a shared 2-core machine, 2 OpenMP threads competing with other jobs ran ~30x slower.
torch.set_num_threads(1)

C = 8
IMG_ENV = dict(cameras=("front",), image_size=32)


def _lr(_progress):
    return 1e-6


@pytest.fixture(scope="module")
def img_ckpt(tmp_path_factory):
    return make_tiny_checkpoint(tmp_path_factory.mktemp("ckpt") / "act")


@pytest.fixture(scope="module")
def img_env():
    env = ChunkStepWrapper(gym.make("MetalTouch-Contour-v0", **IMG_ENV), n_action_steps=C)
    yield env
    env.close()


def _lerobot_chunk(path, obs):
    policy, pre, post = load_act_checkpoint(path)
    return post(policy.predict_action_chunk(pre(observation_to_batch(obs))))[0, :C].reshape(-1).numpy()


def test_deterministic_actor_equals_lerobot_and_vectranspose(img_ckpt, img_env):
    vec = VecTransposeImage(DummyVecEnv([lambda: img_env]))  # what SB3 does to channel-last image obs
    policy = ACTActorCriticPolicy(vec.observation_space, img_env.action_space, _lr, pretrained_path=img_ckpt)
    assert policy.n_action_steps == C and policy.observation_space["observation.images.front"].shape == (3, 32, 32)
    obs, _ = img_env.reset(seed=3)
    action, _ = policy.predict(obs, deterministic=True)  # raw channel-last obs: SB3 transposes it
    np.testing.assert_allclose(action, _lerobot_chunk(img_ckpt, obs), atol=1e-6)
    vec_obs = vec.reset()
    with torch.no_grad():
        actions, values, _ = policy(policy.obs_to_tensor(vec_obs)[0], deterministic=True)
    assert actions.shape == (1, C * 6) and values.shape == (1, 1)


def test_pretrained_weights_untouched_log_std_and_lrs(img_ckpt, img_env):
    policy = ACTActorCriticPolicy(img_env.observation_space, img_env.action_space, _lr, pretrained_path=img_ckpt)
    reference = ACTPolicy.from_pretrained(img_ckpt).model.state_dict()
    for name, value in policy.actor.act.state_dict().items():
        torch.testing.assert_close(value, reference[name], rtol=0, atol=0, msg=name)
    assert not any(k.startswith("vae_encoder") for k in policy.actor.act.state_dict())  # CVAE removed
    critic = policy.critic.act.state_dict()
    assert "decoder_pos_embed.weight" not in critic and "action_head.weight" not in critic
    for name, value in critic.items():
        torch.testing.assert_close(value, reference[name], rtol=0, atol=0, msg=name)
    assert policy.critic.act.backbone is not policy.actor.act.backbone  # independent copy
    torch.testing.assert_close(policy.log_std.data, torch.full((C * 6,), -5.5))
    lrs = {g["name"]: g["lr"] for g in policy.optimizer.param_groups}
    assert lrs == pytest.approx({"actor": 1e-6, "critic": 1e-5})
    assert any(p is policy.log_std for p in policy.optimizer.param_groups[0]["params"])


@pytest.mark.parametrize("features", [dict(), dict(cameras=("front", "wrist"), environment_state=True)],
                         ids=["front+state", "two cameras+state+env state"])
def test_encoder_copy_is_lerobots_forward(tmp_path, features):
    """networks.encoder_inputs / encode_observation copy the encoder half of ``ACT.forward`` (lerobot 0.6.1) for
    the critic: pinned against what LeRobot's own forward, of the unmodified model, feeds its decoder (state,
    environment state, every camera; one backbone call per camera or one for all), and the critic runs it."""
    ckpt = make_tiny_checkpoint(tmp_path / "act", **features)
    policy, pre, post = load_act_checkpoint(ckpt)
    env = gym.make("MetalTouch-Contour-v0", image_size=32, **features)
    obs = [env.reset(seed=seed)[0] for seed in (0, 1)]
    env.close()
    batch = ACTInputs(policy.config, find_normalizers(pre, post)[0])(
        {k: torch.as_tensor(np.stack([o[k] for o in obs])) for k in obs[0]})
    captured = {}
    hook = policy.model.encoder.register_forward_hook(lambda m, i, o: captured.setdefault("out", o))
    with torch.no_grad():
        policy.eval().model(batch)  # LeRobot's ACT.forward, latent 0 at inference
        hook.remove()
        for one_call in (False, True):
            torch.testing.assert_close(encode_observation(policy.model, batch, one_call), captured["out"])
        space = gym.spaces.Box(-np.inf, np.inf, (C * 6,))
        critic = ACTActorCriticPolicy(env.observation_space, space, _lr, pretrained_path=ckpt).critic
        pooled = captured["out"].mean(dim=0)  # Eq. (5): V(s) = MLP(pool(ACT_encoder(s)))
        torch.testing.assert_close(critic({k: torch.as_tensor(np.stack([o[k] for o in obs])) for k in obs[0]}),
                                   critic.value_head(pooled))


def test_bare_config_and_ablations(img_env):
    config = tiny_act_config()
    kwargs = dict(act_config=config, dataset_stats=synthetic_stats(config))
    obs, _ = img_env.reset(seed=0)
    tensor_obs = {k: torch.as_tensor(v)[None] for k, v in obs.items()}
    flat = ACTActorCriticPolicy(img_env.observation_space, img_env.action_space, _lr, critic="flat_decoder", **kwargs)
    assert "decoder" in dict(flat.critic.act.named_children())
    assert flat.predict_values(tensor_obs).shape == (1, 1)
    cvae = ACTActorCriticPolicy(img_env.observation_space, img_env.action_space, _lr, keep_cvae=True, **kwargs)
    with torch.no_grad():
        a, b = cvae.actor(tensor_obs), cvae.actor(tensor_obs)
    assert not torch.equal(a, b)  # z ~ N(0, I) at every forward


def test_bad_inputs(img_ckpt, img_env):
    with pytest.raises(ValueError, match="exactly one"):
        ACTActorCriticPolicy(img_env.observation_space, img_env.action_space, _lr)
    with pytest.raises(ValueError, match="action size is 6 but the env's action size is 7"):
        space = gym.spaces.Box(-1, 1, (C * 7,))
        ACTActorCriticPolicy(img_env.observation_space, space, _lr, pretrained_path=img_ckpt, n_action_steps=C)
    with pytest.raises(ValueError, match="exceeds the checkpoint's chunk_size"):
        space = gym.spaces.Box(-1, 1, (12 * 6,))
        ACTActorCriticPolicy(img_env.observation_space, space, _lr, pretrained_path=img_ckpt)
    state_only = gym.make("MetalTouch-Contour-v0", cameras=())
    with pytest.raises(ValueError, match="observation.images.front"):
        ACTActorCriticPolicy(state_only.observation_space, img_env.action_space, _lr, pretrained_path=img_ckpt)
