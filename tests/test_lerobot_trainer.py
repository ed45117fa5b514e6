"""Checkpoints from LeRobot's own trainer (`lerobot-train`) through `pacact eval`, `pacact train` and `pacact export`.

Two real trainer runs on datasets `pacact collect` wrote, with LeRobot's defaults where they matter: a state-only
policy with the CVAE on (``use_vae=True``), K = ``n_action_steps`` = 100 and the F/T reading among its inputs; and a
camera policy with temporal ensembling, another ``dim_feedforward``, trained on frames rendered with
``visual_meshes``.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import torch
from lerobot.policies.act.modeling_act import ACTPolicy

from pacact_sb3 import PACPPO
from pacact_sb3.cli import main
from pacact_sb3.lerobot_bridge import (
    act_read_features,
    load_act_checkpoint,
    observation_to_batch,
    rendering_settings,
    resolve_checkpoint,
)
from pacact_sb3.train import train

torch.set_num_threads(1)
ENV_ID = "MetalTouch-Contour-v0"
TINY_MODEL = ["--policy.dim_model=32", "--policy.n_heads=2", "--policy.n_encoder_layers=1",
              "--policy.n_decoder_layers=1", "--policy.n_vae_encoder_layers=1", "--policy.latent_dim=8"]
TRAIN_YAML = """
MetalTouch-Contour-v0:
  n_envs: 1
  n_timesteps: 8
  policy: 'ACTPolicy'
  n_steps: 8
  batch_size: 8
  n_epochs: 1
  learning_rate: !!float 1e-5
  env_wrapper:
    - pacact_sb3.ChunkStepWrapper:
        n_action_steps: 5
  env_kwargs: {env_kwargs}
  policy_kwargs: "dict(log_std_init=-3.0, noise_space='normalized')"
"""


def lerobot_train(dataset: Path, out: Path, *flags: str) -> Path:
    """Run LeRobot's trainer CLI (its own entry point, offline) for 2 steps; return its --output_dir."""
    command = [sys.executable, "-c", "from lerobot.scripts.lerobot_train import main; main()",
               "--dataset.repo_id=local/MetalTouch-Contour-v0", f"--dataset.root={dataset}",
               "--policy.type=act", "--policy.device=cpu", "--policy.push_to_hub=false",
               "--policy.pretrained_backbone_weights=null", "--wandb.enable=false", "--num_workers=0",
               "--steps=2", "--batch_size=2", "--save_freq=1", "--log_freq=1", f"--output_dir={out}", *TINY_MODEL,
               *flags]
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1"}
    done = subprocess.run(command, capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    return out


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    root = tmp_path_factory.mktemp("lerobot_train")
    main(["collect", "--env", ENV_ID, "--episodes", "2", "--root", str(root / "state_ds"), "--cameras",
          "--environment-state"])
    main(["collect", "--env", ENV_ID, "--episodes", "2", "--root", str(root / "camera_ds"), "--image-size", "32",
          "--visual-meshes"])
    state = lerobot_train(root / "state_ds", root / "state_run")  # defaults: use_vae, K = n_action_steps = 100
    camera = lerobot_train(root / "camera_ds", root / "camera_run", "--policy.chunk_size=10",
                           "--policy.n_action_steps=1", "--policy.temporal_ensemble_coeff=0.01",
                           "--policy.dim_feedforward=48")
    return {"root": root, "state": state, "camera": camera}


def test_the_trainer_layout_is_found(trained):
    run = trained["state"]
    folder = resolve_checkpoint(run)
    assert folder == run / "checkpoints" / "last" / "pretrained_model"
    assert (folder / "train_config.json").is_file()
    assert resolve_checkpoint(run / "checkpoints" / "last") == folder
    assert resolve_checkpoint(run / "checkpoints" / "000001") == run / "checkpoints" / "000001" / "pretrained_model"
    with pytest.raises(FileNotFoundError, match="config.json"):
        resolve_checkpoint(run / "checkpoints")


def test_act_reads_no_force_although_the_trainer_lists_it(trained):
    """LeRobot's trainer makes every observation.* feature an input; ACT's model never reads observation.force.
    This pins that fact (the reason an env need not provide the reading) against LeRobot's own forward."""
    policy, pre, _ = load_act_checkpoint(trained["state"])
    config = policy.config
    assert config.use_vae and config.n_action_steps == 100 and "observation.force" in config.input_features
    assert set(act_read_features(config)) == {"observation.state", "observation.environment_state"}
    env = gym.make(ENV_ID, cameras=(), environment_state=True)
    obs, _ = env.reset(seed=0)
    env.close()
    chunks = []
    for force in (np.zeros(6), np.full(6, 50.0)):
        batch = pre(observation_to_batch({**obs, "observation.force": force.astype(np.float32)}))
        with torch.inference_mode():
            chunks.append(policy.predict_action_chunk(batch))
    without = pre(observation_to_batch(obs))
    with torch.inference_mode():
        chunks.append(policy.predict_action_chunk(without))
    torch.testing.assert_close(chunks[0], chunks[1], rtol=0, atol=0)
    torch.testing.assert_close(chunks[0], chunks[2], rtol=0, atol=0)


@pytest.mark.parametrize("kind", ["state", "camera"])
def test_pacact_eval_runs_a_trainer_checkpoint(trained, kind, tmp_path):
    main(["eval", "--env", ENV_ID, "--policy", str(trained[kind]), "--episodes", "1", "--seeds", "0",
          "--max-steps", "20", "--out", str(tmp_path)])
    results = json.loads((tmp_path / "results.json").read_text())
    assert list(results) == [f"{kind}_run"] and len(results[f"{kind}_run"]["per_episode"]) == 1


def test_rendering_is_read_through_train_config(trained):
    """The camera run was trained on visual_meshes frames: its train_config.json leads to the dataset's record."""
    assert rendering_settings(resolve_checkpoint(trained["camera"])) == {"visual_meshes": True}
    conf = trained["root"] / "camera.yml"
    conf.write_text(TRAIN_YAML.format(env_kwargs="{image_size: 32}"))
    with pytest.raises(ValueError, match="visual_meshes=True"):
        train(ENV_ID, conf, pretrained=trained["camera"], log_folder=trained["root"] / "refused", eval_freq=0,
              save_freq=0, progress_bar=False, verbose=0)


@pytest.mark.parametrize("kind", ["state", "camera"])
def test_post_train_and_export_back_to_lerobot(trained, kind, tmp_path):
    env_kwargs = {"state": "{cameras: [], environment_state: true}",
                  "camera": "{image_size: 32, visual_meshes: true}"}[kind]
    conf = tmp_path / "run.yml"
    conf.write_text(TRAIN_YAML.format(env_kwargs=env_kwargs))
    final = train(ENV_ID, conf, pretrained=trained[kind], log_folder=tmp_path / "logs", eval_freq=0, save_freq=0,
                  progress_bar=False, verbose=0)
    model = PACPPO.load(final, device="cpu")
    assert model.num_timesteps == 8 and not hasattr(model.policy.actor.act, "vae_encoder")  # CVAE dropped

    main(["export", "--model", str(final), "--out", str(tmp_path / "exported")])
    exported = ACTPolicy.from_pretrained(tmp_path / "exported", local_files_only=True)
    assert not exported.config.use_vae and exported.config.temporal_ensemble_coeff is None
    assert exported.config.n_action_steps == 5
    # LeRobot's select_action on the exported checkpoint executes the chunk PAC-ACT predicts, action by action
    policy, pre, post = load_act_checkpoint(tmp_path / "exported")
    env = gym.make(ENV_ID, **({"cameras": (), "environment_state": True} if kind == "state"
                              else {"image_size": 32, "visual_meshes": True}))
    obs, _ = env.reset(seed=3)
    env.close()
    chunk, _ = model.predict(obs, deterministic=True)
    policy.reset()
    with torch.inference_mode():
        actions = [post(policy.select_action(pre(observation_to_batch(obs)))).squeeze(0).numpy() for _ in range(5)]
    np.testing.assert_allclose(np.stack(actions), chunk.reshape(5, -1), atol=1e-5)
