"""The deployed actor: folded batch norms, one backbone call, the ONNX export and its runner, all exact."""

import json

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import torch
from stable_baselines3.common.env_util import make_vec_env
from tiny_act import make_tiny_checkpoint
from torchvision.ops.misc import FrozenBatchNorm2d

from pacact_sb3 import PACPPO, ChunkStepWrapper
from pacact_sb3.cli import main
from pacact_sb3.deploy import DeployedActor, OnnxRunner, export_onnx
from pacact_sb3.evaluation.runners import SB3Runner
from pacact_sb3.lerobot_bridge import load_act_checkpoint
from pacact_sb3.networks import ACTInputs, build_actor, find_normalizers, predict_chunk

torch.set_num_threads(1)
ENV_ID = "MetalTouch-Contour-v0"
TWO_CAMERAS = dict(cameras=("front", "wrist"), image_size=32)


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory):
    return make_tiny_checkpoint(tmp_path_factory.mktemp("ckpt") / "act", cameras=("front", "wrist"))


@pytest.fixture(scope="module")
def observations():
    env = gym.make(ENV_ID, **TWO_CAMERAS)
    obs, _ = env.reset(seed=0)
    frames = [obs]
    for _ in range(3):
        obs, *_ = env.step(env.action_space.sample() * 0 + obs["observation.state"] + 0.02)
        frames.append(obs)
    env.close()
    return frames


def _tensors(obs):
    return {k: torch.as_tensor(v)[None] for k, v in obs.items()}


def test_predict_chunk_is_lerobots_forward_with_cameras_in_one_call(ckpt, observations):
    policy, pre, post = load_act_checkpoint(ckpt)
    inputs = ACTInputs(policy.config, find_normalizers(pre, post)[0])
    batch = inputs({k: torch.as_tensor(np.stack([o[k] for o in observations])) for k in observations[0]})
    with torch.no_grad():
        lerobot = policy.model(batch)[0]  # LeRobot's ACT.forward, eval mode: latent 0
        for one_call in (False, True):
            for n in (None, 4):  # all K rows, or the first 4 only (one decoder layer: the others are skipped)
                torch.testing.assert_close(predict_chunk(policy.model, batch, n, one_backbone_call=one_call),
                                           lerobot[:, :n], atol=1e-5, rtol=0)


def test_decoding_the_first_rows_only_keeps_the_gradients(ckpt, observations):
    policy, pre, post = load_act_checkpoint(ckpt)
    model = policy.model
    inputs = ACTInputs(policy.config, find_normalizers(pre, post)[0])
    batch = inputs({k: torch.as_tensor(np.stack([o[k] for o in observations])) for k in observations[0]})
    params = [p for p in model.parameters() if p.requires_grad]
    weights = torch.randn(len(observations), 4, 6)
    losses = ((model(batch)[0][:, :4] * weights).sum(), (predict_chunk(model, batch, 4) * weights).sum())
    grads = [torch.autograd.grad(loss, params, allow_unused=True) for loss in losses]
    assert model.config.n_decoder_layers == 1
    for full, first in zip(*grads, strict=True):
        if full is None:
            assert first is None or not first.any()
            continue
        torch.testing.assert_close(first, full, atol=1e-4 * max(1.0, full.abs().max().item()), rtol=0)


def test_deployed_actor_folds_batch_norms_exactly(ckpt, observations):
    actor = build_actor(ckpt, 8)[0].eval()
    deployed = DeployedActor(actor).eval()
    assert not any(isinstance(m, FrozenBatchNorm2d) for m in deployed.modules())
    assert any(isinstance(m, FrozenBatchNorm2d) for m in actor.modules())  # the training actor is untouched
    with torch.no_grad():
        for obs in observations:
            tensors = _tensors(obs)
            np.testing.assert_allclose(deployed(*[tensors[k] for k in deployed.keys]).numpy(),
                                       actor(tensors).numpy(), atol=1e-5)


def test_onnx_export_of_a_zip_runs_like_the_zip(ckpt, observations, tmp_path):
    venv = make_vec_env(ENV_ID, n_envs=1, seed=0, env_kwargs=TWO_CAMERAS, wrapper_class=ChunkStepWrapper,
                        wrapper_kwargs=dict(n_action_steps=5))
    model = PACPPO("ACTPolicy", venv, n_steps=4, batch_size=4, n_epochs=1, seed=0,
                   policy_kwargs=dict(pretrained_path=str(ckpt)))
    with torch.no_grad():
        model.policy.actor.act.action_head.bias.add_(0.01)  # a fine-tuned actor, not the checkpoint's
    model.save(tmp_path / "model.zip")
    assert main(["export", "--format", "onnx", "--model", str(tmp_path / "model.zip"),
                 "--out", str(tmp_path / "actor.onnx")]) == 0

    meta = json.loads((tmp_path / "actor.json").read_text())
    assert [i["name"] for i in meta["inputs"]] == ["observation.state", "observation.images.front",
                                                   "observation.images.wrist"]
    assert meta["inputs"][1] == {"name": "observation.images.front", "shape": ["batch", 32, 32, 3], "dtype": "uint8"}
    assert meta["output"]["shape"] == ["batch", 30] and meta["n_action_steps"] == 5
    assert meta["env_kwargs"] == {"cameras": ["front", "wrist"], "environment_state": False, "image_size": 32,
                                  "visual_meshes": False}

    onnx, sb3 = OnnxRunner(tmp_path / "actor.onnx"), SB3Runner(tmp_path / "model.zip")
    for obs in observations:  # the same chunk as the zip's deterministic actor, within 1e-4 rad
        expected = model.predict(obs, deterministic=True)[0].reshape(5, 6)
        np.testing.assert_allclose(onnx.predict(obs), expected, atol=1e-4)
        sb3.reset()
        np.testing.assert_allclose(np.stack([sb3.act(obs)[0] for _ in range(5)]), expected, atol=1e-6)
    batch = {k: np.stack([observations[0][k], observations[1][k]]) for k in observations[0]}
    assert onnx.session.run(None, batch)[0].shape == (2, 30)  # a leading batch dimension of any size

    main(["eval", "--env", ENV_ID, "--compare", str(tmp_path / "actor.onnx"), str(tmp_path / "model.zip"),
          "--episodes", "1", "--seeds", "0", "--max-steps", "10", "--out", str(tmp_path / "eval")])
    results = json.loads((tmp_path / "eval" / "results.json").read_text())
    assert set(results) == {"actor", "model"}
    assert results["actor"]["per_episode"][0]["steps"] == results["model"]["per_episode"][0]["steps"] == 10

    # --bf16: the deployed graph in bfloat16 autocast, labelled, close to the float32 chunk but not exact
    bf16 = SB3Runner(tmp_path / "model.zip", bf16=True)
    chunk = np.stack([bf16.act(observations[0])[0] for _ in range(5)])
    assert bf16.name == "model (bf16)" and chunk.dtype == np.float32
    np.testing.assert_allclose(chunk, model.predict(observations[0], deterministic=True)[0].reshape(5, 6), atol=0.05)
    main(["eval", "--env", ENV_ID, "--policy", str(tmp_path / "model.zip"), "--bf16", "--episodes", "1", "--seeds",
          "0", "--max-steps", "10", "--out", str(tmp_path / "eval_bf16")])
    assert set(json.loads((tmp_path / "eval_bf16" / "results.json").read_text())) == {"model (bf16)"}


def test_onnx_export_refuses_what_it_must_not_overwrite(ckpt, tmp_path):
    with pytest.raises(ValueError, match=r"\.onnx"):
        export_onnx(ckpt, tmp_path / "actor.bin")
    (tmp_path / "actor.json").write_text('{"my": "notes"}')
    with pytest.raises(FileExistsError, match="already exists"):
        export_onnx(ckpt, tmp_path / "actor.onnx")
    with pytest.raises(FileExistsError, match="not a pacact ONNX actor description"):
        export_onnx(ckpt, tmp_path / "actor.onnx", overwrite=True)
    assert json.loads((tmp_path / "actor.json").read_text()) == {"my": "notes"}
    exported = export_onnx(ckpt, tmp_path / "bc.onnx")  # a LeRobot checkpoint: its n_action_steps actions
    assert json.loads(exported.with_suffix(".json").read_text())["n_action_steps"] == 10
