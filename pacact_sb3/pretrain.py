"""Behaviour cloning of LeRobot's own ``ACTPolicy`` on a LeRobotDataset of expert demonstrations.

The loop is ``lerobot-train``'s, for one process and built from the same LeRobot pieces: the dataset with
``delta_timestamps`` from :func:`~lerobot.datasets.factory.resolve_delta_timestamps`, ``make_policy``,
``make_pre_post_processors`` with the dataset's statistics, the policy's optimizer preset over
``get_optim_params``, ``EpisodeAwareSampler`` (sample-exact resume) and LeRobot's training-state files. The
result is a standard LeRobot checkpoint directory (see :mod:`pacact_sb3.lerobot_bridge`).

Periodic training checkpoints go to ``<out_dir>.training/checkpoints/<step>/`` (``pretrained_model/`` +
``training_state/``, LeRobot's layout, ``last`` links the newest); tensorboard logs to ``log_dir``.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from dataclasses import MISSING, asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Self

import torch
from pacact_envs.recording import RENDERING_FILE

from .lerobot_bridge import (
    check_dataset_folder,
    check_dataset_matches_env,
    check_replaceable,
    load_act_checkpoint,
    policy_features_from_dataset,
    rendering_settings,
    save_act_checkpoint,
)

if TYPE_CHECKING:
    from lerobot.configs.policies import PreTrainedConfig
    from lerobot.configs.types import PolicyFeature
    from lerobot.optim.schedulers import LRSchedulerConfig
    from lerobot.policies.act.configuration_act import ACTConfig

logger = logging.getLogger(__name__)
RUN_FILE = "pretrain_run.json"  # beside LeRobot's training-state files: preset and seed a resumed run reuses
# ACTConfig's optimizer fields as the flat preset records of earlier versions name them
_OLD_NAMES = {"lr": "optimizer_lr", "lr_backbone": "optimizer_lr_backbone", "weight_decay": "optimizer_weight_decay"}


@dataclass(frozen=True, kw_only=True)
class PolicyPreset:
    """What the ACT and Diffusion presets share: ``policy``, the fields of LeRobot's policy config whose values
    differ from LeRobot's defaults (``lerobot-train``'s ``--policy.*`` flags), applied to that config once, in
    :meth:`policy_config`, and the training loop's fields below. Subclasses add their own fields and a
    ``config_class`` static method that imports the config on first use (LeRobot's policy package takes seconds to
    import). Every field is keyword-only.

    :param name: preset name.
    :param images: use the dataset's cameras (at the dataset's resolution) as inputs.
    :param environment_state: use ``observation.environment_state`` (the part's position) as an input.
    :param steps: optimizer steps.
    :param policy: LeRobot config field -> value, where the preset differs from LeRobot's default; an unknown name
        raises ValueError when the config is built (:meth:`check`).
    :param batch_size: samples per step.
    :param grad_clip_norm: gradient-norm clip (LeRobot's ACT and Diffusion optimizer presets: 10).
    :param num_workers: DataLoader worker processes.
    :param cache_items: keep every item the dataset returns in memory, so that only the first epoch pays
        LeRobotDataset's per-item cost (~7 ms for a 100-step action window on this CPU); for small datasets.
    :param log_freq: steps between tensorboard/progress-bar loss logs.
    :param save_freq: steps between resumable training checkpoints (one is always written at the end).
    :param scheduler: learning-rate schedule, a LeRobot ``LRSchedulerConfig`` as ``{"type": name, **fields}``
        (e.g. ``cosine_decay_with_warmup``), built over ``steps``; ``None``: constant.
    """

    name: str
    images: bool
    environment_state: bool
    steps: int
    policy: dict[str, Any] = field(default_factory=dict)
    batch_size: int = 8
    grad_clip_norm: float = 10.0
    num_workers: int = 0
    cache_items: bool = False
    log_freq: int = 100
    save_freq: int = 5_000
    scheduler: dict[str, Any] | None = None
    _SET_BY_CALLER: ClassVar[tuple[str, ...]] = ("device", "input_features", "output_features")

    @staticmethod
    def config_class() -> type[PreTrainedConfig]:
        raise NotImplementedError

    @classmethod
    def from_record(cls, record: dict[str, Any]) -> Self:
        """The preset a training checkpoint recorded (``asdict``, as :data:`RUN_FILE` holds it)."""
        return cls(**record)

    def check(self) -> Self:
        """Return this preset after checking its ``policy`` names against LeRobot's config, and its ``scheduler``.

        :raises ValueError: naming the first override that is not a field of the config, or one that
            :meth:`policy_config` sets from its arguments; on an unknown scheduler type or field.
        """
        config_class = self.config_class()
        known = {f.name for f in fields(config_class)}
        for name in self.policy:
            if name not in known:
                raise ValueError(f"preset {self.name!r}: {name!r} is not a field of LeRobot's {config_class.__name__}")
            if name in self._SET_BY_CALLER:
                raise ValueError(f"preset {self.name!r}: {name!r} is set from the dataset and device, not a preset")
        self.scheduler_config()
        return self

    def policy_value(self, name: str) -> Any:
        """Effective value of LeRobot config field ``name``: this preset's override, else LeRobot's default.

        :raises ValueError: if ``name`` or an override is not a field of the config.
        """
        if name in self.check().policy:
            return self.policy[name]
        config_field = next((f for f in fields(self.config_class()) if f.name == name), None)
        if config_field is None:
            raise ValueError(f"{name!r} is not a field of LeRobot's {self.config_class().__name__}")
        return config_field.default_factory() if config_field.default is MISSING else config_field.default

    def scheduler_config(self) -> LRSchedulerConfig | None:
        """LeRobot's scheduler config named by the subclass's ``scheduler`` field; ``None`` without one.

        :raises ValueError: on an unknown scheduler type or field.
        """
        if self.scheduler is None:
            return None
        from lerobot.optim.schedulers import LRSchedulerConfig

        kind, kwargs = self.scheduler.get("type"), {k: v for k, v in self.scheduler.items() if k != "type"}
        known = LRSchedulerConfig.get_known_choices()
        if kind not in known:
            raise ValueError(f"preset {self.name!r}: scheduler type {kind!r} is not one of LeRobot's {sorted(known)}")
        try:
            return LRSchedulerConfig.get_choice_class(kind)(**kwargs)
        except TypeError as error:
            raise ValueError(f"preset {self.name!r}: scheduler {self.scheduler}: {error}") from None

    def with_policy(self, **overrides: Any) -> Self:
        """This preset with ``overrides`` added to its ``policy`` (replacing those of the same names)."""
        return replace(self, policy={**self.policy, **overrides})

    def policy_config(
        self,
        input_features: dict[str, PolicyFeature],
        output_features: dict[str, PolicyFeature],
        device: str = "cpu",
    ) -> PreTrainedConfig:
        """LeRobot's config with this preset's ``policy`` overrides, for the given features.

        :param input_features: policy inputs (from :func:`.lerobot_bridge.policy_features_from_dataset`).
        :param output_features: policy outputs (``action``).
        :param device: torch device of the policy.
        :raises ValueError: on an override that is not a field of the config.
        """
        return self.check().config_class()(
            device=device, input_features=dict(input_features), output_features=dict(output_features), **self.policy
        )


@dataclass(frozen=True, kw_only=True)
class PretrainPreset(PolicyPreset):
    """Every hyperparameter of one behaviour-cloning run: inputs and optimisation (the fields of
    :class:`PolicyPreset`; ``scheduler`` ``None`` is ACT's LeRobot preset), the ACT architecture and optimizer as
    overrides of LeRobot's ``ACTConfig`` (``policy``: e.g. ``dim_model``, ``chunk_size`` K, ``n_action_steps``
    executed per chunk, ``use_vae``, ``optimizer_lr``).

    :param episodes: demonstrations the preset is sized for: what to record for it (the paper: 800).
    """

    episodes: int

    @staticmethod
    def config_class() -> type[ACTConfig]:
        from lerobot.policies.act.configuration_act import ACTConfig

        return ACTConfig

    @classmethod
    def from_record(cls, record: dict[str, Any]) -> PretrainPreset:
        """The preset a training checkpoint recorded (``asdict``). Records of the earlier flat layout, with the
        ACT fields beside the loop's (``lr``, ``lr_backbone``, ``weight_decay`` for the ``optimizer_*`` ones),
        become ``policy`` overrides: the same effective ``ACTConfig``.

        :param record: ``asdict`` of a preset, as :data:`RUN_FILE` holds it.
        """
        own = {f.name for f in fields(cls)}
        flat = {_OLD_NAMES.get(k, k): v for k, v in record.items() if k not in own}
        return cls(**{k: v for k, v in record.items() if k in own and k != "policy"},
                   policy={**record.get("policy", {}), **flat})

    def act_config(
        self,
        input_features: dict[str, PolicyFeature],
        output_features: dict[str, PolicyFeature],
        device: str = "cpu",
    ) -> ACTConfig:
        """LeRobot ``ACTConfig`` of this preset for the given features (:meth:`~PolicyPreset.policy_config`).

        :param input_features: policy inputs (from :func:`.lerobot_bridge.policy_features_from_dataset`).
        :param output_features: policy outputs (``action``).
        :param device: torch device of the policy.
        :raises ValueError: on an override that is not an ``ACTConfig`` field.
        """
        from lerobot.configs.types import NormalizationMode

        config = self.policy_config(input_features, output_features, device)
        # ACT's default mapping leaves ENV (environment_state) unnormalised; give it the state's treatment.
        config.normalization_mapping = {**config.normalization_mapping, "ENV": NormalizationMode.MEAN_STD}
        return config

    def lerobot_train_flags(self) -> list[str]:
        """``lerobot-train`` flags that train the same policy as :func:`pretrain` with this preset.

        With the same dataset and ``--seed`` the two give the same weights bit for bit (``tests/test_pretrain.py``
        checks it; one torch thread on both sides). Every ``policy`` override is a ``--policy.*`` flag and LeRobot's
        ACT defaults give the rest on both sides. The overrides matter: ``dim_model`` alone moved the state-only
        Contour BC from 72.7% (the presets' 256) to 100% (LeRobot's 512). The trainer uses every ``observation.*``
        feature of the dataset, so for ``images=False`` or ``environment_state=False`` record a dataset without them.

        :raises ValueError: if ``grad_clip_norm`` is not 10 or a ``scheduler`` is set (``lerobot-train`` takes ACT's
            optimizer preset: clip 10, constant learning rate), or on an override that is not an ``ACTConfig`` field.
        """
        if self.grad_clip_norm != 10.0:
            raise ValueError(f"lerobot-train clips gradients at 10 with ACT's preset; got {self.grad_clip_norm}")
        if self.scheduler is not None:
            raise ValueError(f"preset {self.name!r} has a learning-rate schedule; ACT's lerobot-train preset has none")
        mapping = {key: mode.value for key, mode in self.act_config({}, {}).normalization_mapping.items()}
        return [f"--steps={self.steps}", f"--batch_size={self.batch_size}", f"--num_workers={self.num_workers}",
                "--policy.type=act", *(f"--policy.{name}={_flag_value(value)}" for name, value in self.policy.items()),
                f"--policy.normalization_mapping={json.dumps(mapping)}"]


def _flag_value(value: Any) -> str:
    """``value`` as draccus parses it back: ``null``, ``true``/``false``, else ``str``."""
    if value is None:
        return "null"
    return str(value).lower() if isinstance(value, bool) else str(value)


# Paper Sec. "PPO Training Configuration": ResNet-18, 4 x 256 encoder, K=100, c0=10, 200k steps on two
# RGB cameras + joints, LeRobot's ACT defaults otherwise (CVAE, batch 8, lr 1e-5). A GPU job.
PAPER = PretrainPreset(
    name="paper",
    images=True,
    environment_state=False,
    steps=200_000,
    episodes=800,
    policy={
        "dim_model": 256,  # the paper's 4 x 256 encoder (LeRobot: 512; ResNet-18 and 4 layers are its defaults)
        # c0=10 is executed as "predict K=100, run the first 10, replan" (n_action_steps=10; LeRobot: 100): the
        # executed horizon the paper names and the unit the chunk-level MDP later shortens to c=8. LeRobot's
        # temporal ensembling (temporal_ensemble_coeff) replans every step and requires n_action_steps=1, so it
        # cannot express c0.
        "n_action_steps": 10,
        "pretrained_backbone_weights": None,  # random init: ImageNet weights would be downloaded at construction
    },
    num_workers=4,
    log_freq=200,
    save_freq=20_000,
)

# 2 CPU cores: no cameras (joints + the part's position, which ACT accepts instead of images), FFN 1024,
# no CVAE (~0.2 s per batch-32 step), K=100 and c0=10 kept. Sized for a BC policy that succeeds often but not
# always, as the paper's (60% on Contour). Measured at 300 steps (150 deterministic Contour episodes, seeds
# 22/32/42): 10 demonstrations 64%, 30 demonstrations (the demo's) 72.7% at training seed 0 on one thread (78.7%
# on two); over training seeds 0-5 72.7-100%, 87% +- 12% (results/diagnosis/bc_gap/). ~2 min on 2 cores.
CPU = PretrainPreset(
    name="cpu",
    images=False,
    environment_state=True,
    steps=300,
    episodes=30,
    policy={**PAPER.policy, "dim_feedforward": 1024, "use_vae": False, "optimizer_lr": 1e-4,
            "optimizer_lr_backbone": 1e-4},
    batch_size=32,
    cache_items=True,
    log_freq=10,
    save_freq=100,
)

# Square Assembly on 2 CPU cores (robosuite's delta actions at 20 Hz): the cpu preset with K=20 (c0=10 kept) on
# 600 demonstrations for 12,000 steps (~36 min on one shared thread), the rate decaying from 1e-4 to 1e-6 along a
# cosine over the 12,000 steps (a longer --steps holds 1e-6 after them). Measured on the 150 test episodes
# (README, "Square Assembly"): 60.0% (76.0% executing 4 actions per chunk, as the zoo section does; an earlier
# build, session 33: 63.3%), against
# 43.3% / 56.0% for two 6,000-step runs on the same 600 and 46.7-48.7% for 6,000 steps on 200 (the preset
# until session 33). K=100 (5 s of deltas) did not fit: 1000 steps on 50 demonstrations gave 0/50. With a
# constant rate two runs of the same seed scored 48.7% and 36.7%. Record without cameras, with the nut and
# handle state (pacact collect --env SquareAssembly-v0 ... --cameras --environment-state --handle-state).
SQUARE_CPU = replace(CPU, name="square_cpu", steps=12_000, episodes=600, save_freq=2_000,
             scheduler={"type": "cosine_decay_with_warmup", "num_warmup_steps": 0,
                        "num_decay_steps": 12_000, "peak_lr": 1e-4, "decay_lr": 1e-6},
             ).with_policy(chunk_size=20)

PRESETS: dict[str, PretrainPreset] = {
    "paper": PAPER,
    "cpu": CPU,
    # Diamond and Cross on CPU: the cpu preset with a K=20 chunk (c0=10 kept) and 2,500 steps (7.5-10 min on one
    # core). Record with the touched regions in the state (pacact collect ... --environment-state
    # --progress-state): both tasks revisit a state with a different next action. Measured (50 episodes, seed
    # 1000, 30 demonstrations): Diamond 78% and 46% (training seeds 0, 1; 32% without the flags; the cpu preset
    # 0%); Cross 28%, 0% (training seed 1) and 2% (60 demonstrations): not reliable. README "BC on Diamond and
    # Cross", benchmarks/bc_diagnosis.py. The rate stays constant: square_cpu's cosine decay, tried here, scored lower
    # in 5 of 6 data-scaling cells (results/reproduce/data_scaling/cosine/).
    "cpu_k20": replace(CPU, name="cpu_k20", steps=2_500, save_freq=500).with_policy(chunk_size=20),
    "square_cpu": SQUARE_CPU,
    # square_cpu for twice the steps, the cosine over all 24,000 (8.3 passes over the 600 demonstrations' frames;
    # ~40 min on one shared thread). Measured on the 150 test episodes (results/SquareAssembly-v0/bc_levers/): BC
    # 65.3% (78.7% executing 4 actions per chunk), and PAC-ACT from it with the zoo section unchanged 87.1% +- 0.8%
    # over training seeds 22 / 32 / 42, against 81.2% +- 1.9% for nine final models from square_cpu's BC; with the
    # zoo section's critic warm-up (since session 55) 92.0% +- 0.9% (results/SquareAssembly-v0/critic_warmup/).
    "square_cpu_24k": replace(SQUARE_CPU, name="square_cpu_24k", steps=24_000,
                              scheduler={**SQUARE_CPU.scheduler, "num_decay_steps": 24_000}),
    # Tests: a few steps of a tiny transformer (the ResNet-18 backbone is the smallest ACT accepts).
    "tiny": PretrainPreset(
        name="tiny",
        images=True,
        environment_state=True,
        steps=4,
        episodes=2,
        policy={**PAPER.policy, "chunk_size": 10, "n_action_steps": 5, "dim_model": 32, "n_heads": 2,
                "dim_feedforward": 64, "n_encoder_layers": 1, "use_vae": False, "dropout": 0.0,
                "optimizer_lr": 1e-3, "optimizer_lr_backbone": 1e-3},
        batch_size=4,
        cache_items=True,
        log_freq=1,
        save_freq=1_000,
    ),
}


def preset_by_name(presets: dict[str, PolicyPreset], preset: str | PolicyPreset, kind: str) -> Any:
    """``presets[preset]`` for a name, or ``preset`` itself when it is already a preset of that table's type;
    its ``policy`` overrides checked (:meth:`PolicyPreset.check`).

    :raises ValueError: on an unknown name (``kind`` names the table in the message) or override.
    """
    if isinstance(preset, str):
        if preset not in presets:
            raise ValueError(f"unknown {kind} preset {preset!r}; known: {sorted(presets)}")
        preset = presets[preset]
    return preset.check()


def get_preset(preset: str | PretrainPreset) -> PretrainPreset:
    """Return a pretrain preset by name (or the preset itself).

    :raises ValueError: on an unknown name, or an override that is not an ``ACTConfig`` field.
    """
    return preset_by_name(PRESETS, preset, "pretrain")


def training_dir(out_dir: str | os.PathLike) -> Path:
    """Folder of the resumable training checkpoints (and default logs) of the run that writes ``out_dir``."""
    out_dir = Path(out_dir).expanduser().absolute()
    return out_dir.with_name(out_dir.name + ".training")


def pretrain(
    dataset_root: str | os.PathLike,
    out_dir: str | os.PathLike,
    preset: str | PretrainPreset = "cpu",
    repo_id: str | None = None,
    steps: int | None = None,
    resume: bool = False,
    seed: int = 0,
    device: str = "cpu",
    log_dir: str | os.PathLike | None = None,
    env_id: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
    overwrite: bool = False,
    num_threads: int | None = None,
    progress: bool = True,
) -> Path:
    """Train LeRobot ACT by behaviour cloning on a local LeRobotDataset and write a LeRobot checkpoint.

    :param dataset_root: LeRobotDataset folder (v3, e.g. from ``pacact collect``); read offline.
    :param out_dir: checkpoint directory to create (``config.json``, ``model.safetensors``, processors).
    :param preset: ``"paper"``, ``"cpu"``, ``"square_cpu"``, ``"square_cpu_24k"``, ``"tiny"`` or a
        :class:`PretrainPreset`.
    :param repo_id: LeRobot repo id of the dataset (only a label offline; default ``local/<folder name>``).
    :param steps: total optimizer steps (default: the preset's); with ``resume`` the count continues.
    :param resume: continue from the newest training checkpoint of this ``out_dir``, with the policy,
        processors, optimizer, RNG, data order, preset and seed saved there (``preset``, ``seed`` unused);
        without a checkpoint, start from scratch (so a pipeline can always pass ``resume=True``).
    :param seed: seed of initialisation and data order.
    :param device: torch device (``"cpu"``, ``"cuda"``).
    :param log_dir: tensorboard folder (default ``<out_dir>.training/logs``).
    :param env_id: if given, first check that the dataset matches this env (made with ``env_kwargs``).
    :param env_kwargs: env constructor arguments for that check.
    :param overwrite: replace an existing ``out_dir`` and discard previous training checkpoints (unless
        resuming from them).
    :param num_threads: torch CPU threads (default: torch's, one per core).
    :param progress: show a tqdm progress bar.
    :return: ``out_dir``.
    :raises ValueError: on an unknown preset or ``ACTConfig`` override, bad ``steps``, a dataset that does not
        match ``env_id``, or a resume on a dataset whose policy inputs differ from the interrupted run's.
    :raises FileNotFoundError: if ``dataset_root`` is not a LeRobot dataset.
    :raises FileExistsError: if ``out_dir`` exists (without ``overwrite``), or training checkpoints exist
        and neither ``resume`` nor ``overwrite`` is set.
    """
    # Every check first: none of them needs the dataset's frames or a model.
    dataset_root = Path(dataset_root).expanduser().absolute()
    check_dataset_folder(dataset_root)
    out_dir = Path(out_dir).expanduser().absolute()
    cfg, seed, train_dir, resume_from = training_run(get_preset(preset), seed, steps, out_dir, resume, overwrite)

    from lerobot.datasets.factory import resolve_delta_timestamps
    from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata

    repo_id = repo_id or f"local/{dataset_root.name}"
    meta = LeRobotDatasetMetadata(repo_id, root=dataset_root)
    if env_id is not None:
        check_dataset_matches_env(meta, env_id, env_kwargs)
    input_features, output_features = policy_features_from_dataset(
        meta.features, images=cfg.images, environment_state=cfg.environment_state
    )
    unused = [k for k in meta.video_keys if k not in input_features]
    if unused:
        logger.warning("LeRobotDataset decodes every video, also the unused %s: record without them", unused)

    if num_threads is not None:
        torch.set_num_threads(num_threads)
    if resume_from is not None:
        policy, preprocessor, postprocessor = load_act_checkpoint(resume_from / "pretrained_model", device=device)
        config = policy.config
        check_resume_inputs(config.input_features, input_features)
    else:
        from lerobot.policies.factory import make_policy, make_pre_post_processors
        from lerobot.utils.random_utils import set_seed

        set_seed(seed)
        config = cfg.act_config(input_features, output_features, device=device)
        policy = make_policy(config, ds_meta=meta)
        preprocessor, postprocessor = make_pre_post_processors(config, dataset_stats=meta.stats)

    dataset = LeRobotDataset(
        repo_id,
        root=dataset_root,
        delta_timestamps=resolve_delta_timestamps(config, meta),
        video_backend="pyav",  # torchcodec needs a system FFmpeg
        return_uint8=True,
    )
    _train(
        policy,
        (preprocessor, postprocessor),
        dataset,
        cfg,
        train_dir,
        resume_from,
        seed,
        log_dir,
        progress,
    )
    info = {
        "preset": asdict(cfg),
        "dataset": str(dataset_root),
        "repo_id": repo_id,
        "episodes": dataset.num_episodes,
        "frames": dataset.num_frames,
        "steps": cfg.steps,
        "seed": seed,
        "final_loss": _read_json(train_dir / "checkpoints" / "last" / "training_state" / "losses.json")["loss"],
        # The same data, seed and kernel set give the same weights bit for bit; another CPU picks other kernels
        # unless ATEN_CPU_CAPABILITY pins these (README "Pretraining ACT"). Of the process that finished the run.
        "torch": torch.__version__,
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),
    }
    return save_act_checkpoint(
        policy,
        preprocessor,
        postprocessor,
        out_dir,
        overwrite=overwrite,
        extra_files={"pretrain_info.json": json.dumps(info, indent=2),
                     RENDERING_FILE: json.dumps(rendering_settings(dataset_root))},
    )


def _train(
    policy,
    processors: tuple,
    dataset,
    cfg: PretrainPreset,
    train_dir: Path,
    resume_from: Path | None,
    seed: int,
    log_dir: str | os.PathLike | None,
    progress: bool,
) -> None:
    """``lerobot-train``'s offline loop for one process; checkpoints to ``train_dir/checkpoints``."""
    from lerobot.common.train_utils import load_training_state
    from lerobot.datasets import EpisodeAwareSampler, compute_sampler_state
    from torch.utils.tensorboard import SummaryWriter
    from tqdm.auto import tqdm

    config = policy.config
    preprocessor = processors[0]
    optimizer = config.get_optimizer_preset().build(policy.get_optim_params())
    schedule = cfg.scheduler_config()
    scheduler = schedule.build(optimizer, cfg.steps) if schedule is not None else None
    step = 0
    if resume_from is not None:
        step, optimizer, scheduler = load_training_state(resume_from, optimizer, scheduler)
    if step >= cfg.steps:
        logger.info("the checkpoint is at step %d >= steps=%d: nothing to train", step, cfg.steps)
        return

    sampler = EpisodeAwareSampler(
        dataset.meta.episodes["dataset_from_index"],
        dataset.meta.episodes["dataset_to_index"],
        episode_indices_to_use=dataset.episodes,
        shuffle=True,
        seed=seed,
        absolute_to_relative_idx=dataset.absolute_to_relative_idx,
    )
    if step > 0:
        sampler.load_state_dict(compute_sampler_state(step, len(sampler), cfg.batch_size, 1))
    device = torch.device(config.device)
    dataloader = torch.utils.data.DataLoader(
        _ItemCache(dataset) if cfg.cache_items else dataset,
        batch_size=cfg.batch_size,
        sampler=sampler,
        num_workers=cfg.num_workers,
        pin_memory=device.type == "cuda",
        persistent_workers=cfg.num_workers > 0,
    )
    batches = _cycle(dataloader, resume_from)
    writer = SummaryWriter(str(log_dir or train_dir / "logs"), purge_step=step or None)
    policy.train()
    window: dict[str, list[float]] = {}
    logged: dict[str, float] = {}
    kind = type(policy).__name__.removesuffix("Policy")  # ACT, Diffusion
    bar = tqdm(total=cfg.steps, initial=step, desc=f"pretrain {kind} ({cfg.name})", unit="step", disable=not progress)
    start = time.perf_counter()
    try:
        while step < cfg.steps:
            batch = next(batches)
            for key in dataset.meta.camera_keys:
                if key in batch and batch[key].dtype == torch.uint8:
                    batch[key] = batch[key].to(torch.float32) / 255.0
            loss, loss_dict = policy.forward(preprocessor(batch))
            loss.backward()
            grad_norm = torch.nn.utils.clip_grad_norm_(policy.parameters(), cfg.grad_clip_norm)
            optimizer.step()
            optimizer.zero_grad()
            if scheduler is not None:
                scheduler.step()
            step += 1
            bar.update(1)

            for key, value in {"loss": loss.item(), "grad_norm": grad_norm.item(), **(loss_dict or {})}.items():
                window.setdefault(key, []).append(float(value))
            if step % cfg.log_freq == 0 or step == cfg.steps:
                means = {key: sum(values) / len(values) for key, values in window.items()}
                for key, value in means.items():
                    writer.add_scalar(f"pretrain/{key}", value, step)
                writer.add_scalar("pretrain/lr", optimizer.param_groups[0]["lr"], step)
                writer.add_scalar("pretrain/steps_per_s", len(window["loss"]) / (time.perf_counter() - start), step)
                bar.set_postfix(loss=f"{means['loss']:.4f}")
                window, start, logged = {}, time.perf_counter(), means
            if step % cfg.save_freq == 0 or step == cfg.steps:
                _save_training_checkpoint(train_dir, step, cfg, seed, policy, processors, optimizer, scheduler, logged)
    finally:
        bar.close()
        writer.close()


def _cycle(dataloader: torch.utils.data.DataLoader, resume_from: Path | None) -> Iterator[dict]:
    """LeRobot's ``cycle`` over the batches, made so that a resumed run draws the noise of the uninterrupted one.

    Each new iterator draws the DataLoader's base seed from torch's RNG. A fresh run drew its first before step 1;
    a resumed run draws it at the checkpoint's RNG state, which shifts every later diffusion timestep and noise (and
    ACT's dropout and latent samples). So a resumed run makes its first iterator, then restores that state.
    """
    from lerobot.common.train_utils import TRAINING_STATE_DIR
    from lerobot.utils.random_utils import load_rng_state

    iterator = iter(dataloader)
    if resume_from is not None:
        load_rng_state(resume_from / TRAINING_STATE_DIR)
    while True:
        try:
            yield next(iterator)
        except StopIteration:
            iterator = iter(dataloader)


class _ItemCache(torch.utils.data.Dataset):
    """Every item of ``dataset`` (decoded, action window included) kept after its first read."""

    def __init__(self, dataset: torch.utils.data.Dataset) -> None:
        self.dataset = dataset
        self.items: dict[int, dict] = {}

    def __len__(self) -> int:
        return len(self.dataset)

    def __getitem__(self, idx: int) -> dict:
        if idx not in self.items:
            self.items[idx] = self.dataset[idx]
        return self.items[idx]


def _save_training_checkpoint(
    train_dir: Path,
    step: int,
    cfg: PretrainPreset,
    seed: int,
    policy,
    processors: tuple,
    optimizer,
    scheduler,
    losses: dict,
) -> None:
    """Write ``checkpoints/<step>`` atomically, point ``last`` at it and delete the older ones.

    ``losses`` (the last logged window means) go to ``training_state/losses.json``.
    """
    from lerobot.common.train_utils import get_step_identifier, save_training_state, update_last_checkpoint

    root = train_dir / "checkpoints"
    root.mkdir(parents=True, exist_ok=True)
    final = root / get_step_identifier(step, cfg.steps)
    staging = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-", dir=root))
    try:
        save_act_checkpoint(policy, *processors, staging / "pretrained_model")
        save_training_state(staging, step, optimizer, scheduler, batch_size=cfg.batch_size, num_processes=1)
        (staging / "training_state" / "losses.json").write_text(json.dumps({"step": step, **losses}))
        (staging / "training_state" / RUN_FILE).write_text(json.dumps({"preset": asdict(cfg), "seed": seed}))
        if final.exists():
            shutil.rmtree(final)
        staging.rename(final)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    update_last_checkpoint(final)
    for old in root.iterdir():
        if old.name not in (final.name, "last") and not old.name.startswith("."):
            shutil.rmtree(old, ignore_errors=True)


def _read_json(path: Path) -> dict:
    return json.loads(path.read_text())


def check_resume_inputs(trained: dict, given: dict) -> None:
    """Refuse to resume a run on a dataset whose policy inputs (names or shapes) differ from the interrupted run's.

    :param trained: the checkpoint's ``config.input_features``.
    :param given: the inputs this dataset gives (:func:`.lerobot_bridge.policy_features_from_dataset`).
    :raises ValueError: naming both sets of inputs.
    """
    trained_shapes, given_shapes = ({name: tuple(f.shape) for name, f in sorted(inputs.items())}
                                    for inputs in (trained, given))
    if trained_shapes != given_shapes:
        raise ValueError(
            f"the checkpoint was trained on inputs {trained_shapes}, this dataset gives {given_shapes}: "
            "resume on the dataset of the interrupted run"
        )


def training_run(
    cfg: PolicyPreset, seed: int, steps: int | None, out_dir: Path, resume: bool, overwrite: bool
) -> tuple[PolicyPreset, int, Path, Path | None]:
    """Check a pretraining run's output folders before any work, and settle what it trains.

    :param cfg: the requested preset; a resumed run keeps the one its checkpoint recorded (:data:`RUN_FILE`).
    :param seed: the requested seed; likewise replaced by the recorded one when resuming.
    :param steps: total optimizer steps (``None``: the preset's).
    :param out_dir: the checkpoint folder to write.
    :param resume: continue from the newest training checkpoint if there is one (a fresh start otherwise).
    :param overwrite: allow replacing ``out_dir`` and discarding earlier training checkpoints.
    :return: preset, seed, training folder, and the checkpoint to resume from (``None``: a fresh start, any earlier
        checkpoints removed).
    :raises ValueError: on bad ``steps``, or fewer than the checkpoint has done.
    :raises FileExistsError: if ``out_dir`` exists without ``overwrite``, or checkpoints of an earlier run exist
        and neither ``resume`` nor ``overwrite`` is set.
    """
    if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int) or steps < 1):
        raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
    if out_dir.exists() and not overwrite:
        raise FileExistsError(f"{out_dir} already exists; pass overwrite=True to replace it")
    check_replaceable(out_dir)  # before the work: --overwrite replaces a checkpoint, nothing else
    train_dir = training_dir(out_dir)
    last = train_dir / "checkpoints" / "last"
    if resume and not last.exists():
        logger.info("no training checkpoint at %s to resume: training from scratch", last)
        resume = False
    if resume:  # the interrupted run's hyperparameters and seed; only the total step count may change
        run = _read_json(last / "training_state" / RUN_FILE)
        cfg, seed = type(cfg).from_record(run["preset"]), run["seed"]
        done = _read_json(last / "training_state" / "training_step.json")["step"]  # LeRobot's TRAINING_STEP
        if steps is not None and steps < done:
            raise ValueError(f"the checkpoint {last} is already at {done} steps: resume with steps >= {done} "
                             f"(got {steps}), or start over (resume=False, overwrite=True)")
    if not resume and (train_dir / "checkpoints").exists():
        if not overwrite:
            raise FileExistsError(
                f"{train_dir} holds checkpoints of an earlier run; pass resume=True to continue it "
                "or overwrite=True to start over"
            )
        shutil.rmtree(train_dir / "checkpoints")
    return (replace(cfg, steps=steps) if steps is not None else cfg), seed, train_dir, last if resume else None
