"""Tiny LeRobot ACT checkpoints for offline tests (random weights, synthetic normalisation stats)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
import yaml

IMAGE_SIZE = 32
CAMERAS = ("front",)
STATE_ONLY = {"cameras": (), "environment_state": True}  # env kwargs a state-only tiny checkpoint fits


def tiny_act_config(cameras=CAMERAS, image_size: int = IMAGE_SIZE, environment_state: bool = False,
                    chunk_size: int = 10, action_dim: int = 6, use_vae: bool = True, state_dim: int = 6,
                    env_dim: int = 3):
    """A tiny ACTConfig whose features match MetalTouch made with the same cameras / sizes (other envs: set
    ``state_dim``, ``env_dim``, ``action_dim``, e.g. 9, 7, 7 for SquareAssembly)."""
    from lerobot.configs.types import FeatureType, PolicyFeature
    from lerobot.policies.act.configuration_act import ACTConfig

    inputs = {"observation.state": PolicyFeature(type=FeatureType.STATE, shape=(state_dim,))}
    for cam in cameras:
        inputs[f"observation.images.{cam}"] = PolicyFeature(type=FeatureType.VISUAL, shape=(3, image_size, image_size))
    if environment_state:
        inputs["observation.environment_state"] = PolicyFeature(type=FeatureType.ENV, shape=(env_dim,))
    outputs = {"action": PolicyFeature(type=FeatureType.ACTION, shape=(action_dim,))}
    return ACTConfig(
        input_features=inputs, output_features=outputs, device="cpu", chunk_size=chunk_size,
        n_action_steps=chunk_size, dim_model=32, n_heads=2, dim_feedforward=64, n_encoder_layers=1,
        n_decoder_layers=1, n_vae_encoder_layers=1, latent_dim=8, use_vae=use_vae,
        pretrained_backbone_weights=None,
    )


def synthetic_stats(config) -> dict[str, dict[str, torch.Tensor]]:
    """Plausible dataset statistics: joint angles around the Metal Touch home pose, images ~ ImageNet."""
    home = torch.tensor([-0.30236, -1.56885, 2.14481, -2.14676, -1.5708, -1.87316])
    stats = {}
    for key, feature in {**config.input_features, **config.output_features}.items():
        if key.startswith("observation.images."):
            stats[key] = {"mean": torch.tensor([0.485, 0.456, 0.406]).view(3, 1, 1),
                          "std": torch.tensor([0.229, 0.224, 0.225]).view(3, 1, 1)}
        elif key == "observation.environment_state":
            d = feature.shape[0]
            mean = torch.tensor([0.5, 0.0, 0.1]) if d == 3 else torch.zeros(d)
            stats[key] = {"mean": mean, "std": torch.full((d,), 0.05 if d == 3 else 0.5)}
        else:
            d = feature.shape[0]
            mean = home[:d] if d <= 6 else torch.zeros(d)
            stats[key] = {"mean": mean, "std": torch.full((d,), 0.2), "min": mean - 1.0, "max": mean + 1.0}
    return stats


def make_tiny_checkpoint(out_dir: str | Path, seed: int = 0, **config_kwargs) -> Path:
    """Write a LeRobot ACT checkpoint dir (config, weights, both processors) with a tiny random ACT."""
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.factory import make_pre_post_processors

    torch.manual_seed(seed)
    np.random.seed(seed)
    config = tiny_act_config(**config_kwargs)
    policy = ACTPolicy(config)
    # Small action head so the random policy stays near the (home-pose) action mean in env units.
    with torch.no_grad():
        policy.model.action_head.weight.mul_(0.05)
        policy.model.action_head.bias.zero_()
    pre, post = make_pre_post_processors(config, dataset_stats=synthetic_stats(config))
    out_dir = Path(out_dir)
    policy.save_pretrained(out_dir)
    pre.save_pretrained(out_dir)
    post.save_pretrained(out_dir)
    return out_dir


def tiny_zoo_yaml(env_id: str = "MetalTouch-Contour-v0", n_action_steps: int = 4, env_kwargs: dict | None = None,
                  **hyperparams) -> str:
    """A zoo-style YAML file with one tiny PAC-ACT section (state-only env unless ``env_kwargs``).

    :param hyperparams: keys that replace or add to the defaults (2 envs, 16 chunk steps of 4 per update).
    """
    section = {
        "n_envs": 2, "n_timesteps": 16, "policy": "ACTPolicy", "n_steps": 4, "batch_size": 8, "n_epochs": 1,
        "learning_rate": "lin_1e-4",
        "env_wrapper": [{"pacact_sb3.ChunkStepWrapper": {"n_action_steps": n_action_steps}}],
        "env_kwargs": {"cameras": [], "environment_state": True} if env_kwargs is None else env_kwargs,
        **hyperparams,
    }
    return yaml.safe_dump({env_id: section}, sort_keys=False)


def load_benchmark(name: str):
    """benchmarks/NAME.py (a diagnosis script behind the README's figures) as a module."""
    import importlib.util

    path = Path(__file__).parents[1] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
