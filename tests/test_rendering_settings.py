"""The rendering a vision policy was pretrained on (visual_meshes) travels dataset -> checkpoint -> evaluation and
post-training, and a mismatch is refused before anything is written."""

import json
import os

os.environ["HF_HUB_OFFLINE"] = "1"

import pytest
import torch
from pacact_envs.recording import RENDERING_FILE, record_dataset

import pacact_sb3  # noqa: F401
from pacact_sb3.evaluation.runners import LeRobotACTRunner
from pacact_sb3.lerobot_bridge import rendering_settings
from pacact_sb3.pretrain import pretrain
from pacact_sb3.train import train

torch.set_num_threads(1)
ENV_ID = "MetalTouch-Contour-v0"
ZOO = """
MetalTouch-Contour-v0:
  n_envs: 1
  n_timesteps: 4
  policy: 'ACTPolicy'
  n_steps: 4
  batch_size: 4
  n_epochs: 1
  env_wrapper:
    - pacact_sb3.ChunkStepWrapper:
        n_action_steps: 4
  env_kwargs:
    cameras: [front]
    image_size: 32
    visual_meshes: {visual_meshes}
"""


@pytest.fixture(scope="module")
def detailed_mesh_checkpoint(tmp_path_factory):
    root = tmp_path_factory.mktemp("render")
    record_dataset(ENV_ID, 1, root / "dataset", image_size=32, cameras=("front",), visual_meshes=True)
    return root, pretrain(root / "dataset", root / "act", preset="tiny", progress=False)


def test_rendering_travels_from_dataset_to_checkpoint_and_evaluation(detailed_mesh_checkpoint):
    root, checkpoint = detailed_mesh_checkpoint
    assert json.loads((root / "dataset" / "meta" / RENDERING_FILE).read_text()) == {"visual_meshes": True}
    assert rendering_settings(checkpoint) == {"visual_meshes": True}
    assert LeRobotACTRunner(checkpoint).env_kwargs()["visual_meshes"] is True
    assert rendering_settings(root) == {"visual_meshes": False}  # a folder that says nothing: the default


def test_train_refuses_other_rendering_and_writes_nothing(detailed_mesh_checkpoint, tmp_path):
    _, checkpoint = detailed_mesh_checkpoint
    for visual_meshes in ("false", "true"):
        (tmp_path / f"zoo_{visual_meshes}.yml").write_text(ZOO.format(visual_meshes=visual_meshes))
    with pytest.raises(ValueError, match="visual_meshes=True.*visual_meshes=False"):
        train(ENV_ID, tmp_path / "zoo_false.yml", pretrained=checkpoint, log_folder=tmp_path / "logs",
              progress_bar=False, verbose=0)
    assert not (tmp_path / "logs").exists()
    final = train(ENV_ID, tmp_path / "zoo_true.yml", pretrained=checkpoint, log_folder=tmp_path / "ok", save_freq=0,
                  eval_freq=0, progress_bar=False, verbose=0)
    assert final.exists()
