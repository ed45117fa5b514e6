"""Behaviour cloning of LeRobot's own ``DiffusionPolicy`` (the paper's Diffusion Policy baseline).

The same one-process ``lerobot-train`` loop as :mod:`pacact_sb3.pretrain` (``make_policy``, the dataset's
statistics, the policy's optimizer preset, ``EpisodeAwareSampler``, LeRobot's training-state files), on the same
datasets; the checkpoint is a standard LeRobot folder that ``pacact eval`` runs with the rollout code of ACT
(:class:`~pacact_sb3.evaluation.runners.LeRobotDiffusionRunner`). Every preset but ``tiny`` uses LeRobot's
Diffusion schedule (cosine decay after 500 warm-up steps): at a constant rate the final model's success is one draw
from a wide spread.

Needs LeRobot's ``diffusion`` extra (the ``diffusers`` package, for the DDPM/DDIM noise schedulers).
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from pacact_envs.recording import RENDERING_FILE

from .lerobot_bridge import (
    check_dataset_folder,
    policy_features_from_dataset,
    rendering_settings,
    save_act_checkpoint,
)
from .pretrain import PolicyPreset, _train, check_resume_inputs, preset_by_name, training_run

if TYPE_CHECKING:
    from lerobot.policies.diffusion.configuration_diffusion import DiffusionConfig

MISSING_EXTRA = "LeRobot's DiffusionPolicy needs the diffusers package: pip install 'lerobot[diffusion]'"


@dataclass(frozen=True, kw_only=True)
class DiffusionPreset(PolicyPreset):
    """Every hyperparameter of one Diffusion Policy run: the loop's (the fields of
    :class:`~.pretrain.PolicyPreset`; LeRobot's Diffusion preset, which ``paper`` copies, has a cosine
    ``scheduler``), the policy as overrides of LeRobot's ``DiffusionConfig`` (``policy``: e.g. ``horizon``,
    ``n_action_steps``, ``down_dims``, ``noise_scheduler_type``, ``num_inference_steps``).

    :param batch_size: samples per step (LeRobot's Diffusion default 64, where ACT's is 8).
    """

    batch_size: int = 64

    @staticmethod
    def config_class() -> type[DiffusionConfig]:
        from lerobot.policies.diffusion.configuration_diffusion import DiffusionConfig

        return DiffusionConfig

    def diffusion_config(self, input_features: dict, output_features: dict, device: str = "cpu") -> DiffusionConfig:
        """LeRobot ``DiffusionConfig`` of this preset for the given features
        (:meth:`~.pretrain.PolicyPreset.policy_config`).

        :param input_features: policy inputs (from :func:`.lerobot_bridge.policy_features_from_dataset`).
        :param output_features: policy outputs (``action``).
        :param device: torch device of the policy.
        :raises ValueError: on an override that is not a ``DiffusionConfig`` field.
        """
        from lerobot.configs.types import NormalizationMode

        config = self.policy_config(input_features, output_features, device)
        config.normalization_mapping = {**config.normalization_mapping, "ENV": NormalizationMode.MIN_MAX}
        return config


# Where every preset differs from LeRobot's DiffusionConfig defaults.
_DIFFUSION = {
    "horizon": 16,  # 16 denoised, 8 executed actions: the original Diffusion Policy's (LeRobot: 64 and 32)
    "n_action_steps": 8,
    # Group norm instead of batch norm in the ResNet: the original Diffusion Policy's choice for a backbone trained
    # from scratch; batch norm also fails on a 1 x 1 feature map of small images.
    "use_group_norm": True,
    "pretrained_backbone_weights": None,  # random init: ImageNet weights would be downloaded at construction
}

DIFFUSION_PRESETS: dict[str, DiffusionPreset] = {
    # Paper: 800 demonstrations, 200k steps, the two cameras; LeRobot's DiffusionPolicy defaults otherwise
    # (U-Net 512-1024-2048, DDPM 100 steps, lr 1e-4 with its cosine schedule after 500 warm-up steps). A GPU job.
    "paper": DiffusionPreset(name="paper", images=True, environment_state=False, steps=200_000, policy=_DIFFUSION,
                             num_workers=4, log_freq=200, save_freq=20_000,
                             scheduler={"type": "diffuser", "name": "cosine", "num_warmup_steps": 500}),
    # 2 CPU cores: state-only inputs (as the cpu ACT preset), a small U-Net (64-128-256, 4.0M parameters) and DDIM
    # with 10 denoising steps at inference; 9,000 steps (~40 min on one core), ~50 ms per decision. LeRobot's cosine
    # schedule: at a constant lr 1e-4 Contour's final model scored 12-96% on the validation episodes from one
    # 500-step stretch to the next; with the schedule 98% and 86% (seeds 0, 1). results/reproduce/success/
    # diffusion_policy/MetalTouch-Contour-v0/noise_stream/.
    "cpu": DiffusionPreset(name="cpu", images=False, environment_state=True, steps=9_000,
                           policy={**_DIFFUSION, "down_dims": (64, 128, 256), "diffusion_step_embed_dim": 32,
                                   "noise_scheduler_type": "DDIM", "num_inference_steps": 10},
                           cache_items=True, log_freq=50, save_freq=500,
                           scheduler={"type": "diffuser", "name": "cosine", "num_warmup_steps": 500}),
    # Tests: a few steps of a tiny U-Net.
    "tiny": DiffusionPreset(name="tiny", images=False, environment_state=True, steps=2,
                            policy={**_DIFFUSION, "horizon": 8, "n_action_steps": 4, "down_dims": (16, 32),
                                    "n_groups": 4, "diffusion_step_embed_dim": 8, "noise_scheduler_type": "DDIM",
                                    "num_train_timesteps": 10, "num_inference_steps": 2},
                            batch_size=4, cache_items=True, log_freq=1, save_freq=1_000),
}


def diffusion_available() -> bool:
    """Whether LeRobot's ``diffusion`` extra (``diffusers``) is installed."""
    from lerobot.utils.import_utils import _diffusers_available

    return bool(_diffusers_available)


def get_diffusion_preset(preset: str | DiffusionPreset) -> DiffusionPreset:
    """A preset by name (or the preset itself).

    :raises ValueError: on an unknown name, or an override that is not a ``DiffusionConfig`` field.
    """
    return preset_by_name(DIFFUSION_PRESETS, preset, "diffusion")


def pretrain_diffusion(
    dataset_root: str | os.PathLike,
    out_dir: str | os.PathLike,
    preset: str | DiffusionPreset = "cpu",
    steps: int | None = None,
    seed: int = 0,
    device: str = "cpu",
    resume: bool = True,
    overwrite: bool = False,
    repo_id: str | None = None,
    log_dir: str | os.PathLike | None = None,
    progress: bool = True,
) -> Path:
    """Train LeRobot's ``DiffusionPolicy`` by behaviour cloning on a local LeRobotDataset; write a checkpoint.

    :param dataset_root: LeRobotDataset folder (e.g. from ``pacact collect``).
    :param out_dir: checkpoint directory to create.
    :param preset: ``"paper"``, ``"cpu"``, ``"tiny"`` or a :class:`DiffusionPreset`.
    :param steps: total optimizer steps (default: the preset's); with ``resume`` the count continues.
    :param seed: seed of initialisation and data order.
    :param device: torch device.
    :param resume: continue from the newest training checkpoint of this ``out_dir`` if there is one, with the
        preset and seed recorded there (``preset``, ``seed`` unused).
    :param overwrite: replace an existing ``out_dir`` and discard earlier training checkpoints (unless resuming).
    :param repo_id: LeRobot repo id of the dataset (a label offline; default ``local/<folder name>``).
    :param log_dir: tensorboard folder (default ``<out_dir>.training/logs``).
    :param progress: show a tqdm progress bar.
    :return: ``out_dir``.
    :raises ImportError: without the ``diffusers`` package.
    :raises FileExistsError: as :func:`~.pretrain.training_run` (``out_dir`` exists without ``overwrite``, ...).
    :raises ValueError: when resuming on a dataset whose policy inputs differ from the interrupted run's.
    """
    if not diffusion_available():
        raise ImportError(MISSING_EXTRA)
    from lerobot.datasets.factory import resolve_delta_timestamps
    from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata
    from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy
    from lerobot.policies.factory import make_policy, make_pre_post_processors
    from lerobot.utils.random_utils import set_seed

    dataset_root, out_dir = Path(dataset_root).expanduser().absolute(), Path(out_dir).expanduser().absolute()
    check_dataset_folder(dataset_root)
    cfg, seed, train_dir, resume_from = training_run(get_diffusion_preset(preset), seed, steps, out_dir, resume,
                                                     overwrite)
    repo_id = repo_id or f"local/{dataset_root.name}"
    meta = LeRobotDatasetMetadata(repo_id, root=dataset_root)
    inputs, outputs = policy_features_from_dataset(meta.features, images=cfg.images,
                                                   environment_state=cfg.environment_state)
    if resume_from is not None:
        policy = DiffusionPolicy.from_pretrained(resume_from / "pretrained_model", local_files_only=True)
        config = policy.config
        check_resume_inputs(config.input_features, inputs)
        pre, post = make_pre_post_processors(config, pretrained_path=str(resume_from / "pretrained_model"))
    else:
        set_seed(seed)
        config = cfg.diffusion_config(inputs, outputs, device=device)
        policy = make_policy(config, ds_meta=meta)
        pre, post = make_pre_post_processors(config, dataset_stats=meta.stats)
    dataset = LeRobotDataset(repo_id, root=dataset_root, delta_timestamps=resolve_delta_timestamps(config, meta),
                             video_backend="pyav", return_uint8=True)
    _train(policy, (pre, post), dataset, cfg, train_dir, resume_from, seed, log_dir, progress)
    info = {"preset": asdict(cfg), "dataset": str(dataset_root), "episodes": dataset.num_episodes,
            "steps": cfg.steps, "parameters": sum(p.numel() for p in policy.parameters())}
    return save_act_checkpoint(policy, pre, post, out_dir, overwrite=overwrite, extra_files={
        "pretrain_info.json": json.dumps(info, indent=2), RENDERING_FILE: json.dumps(rendering_settings(dataset_root))})
