"""The one place that knows LeRobot's formats: ACT checkpoints, processors, features and batches.

(LeRobot's training machinery, ``lerobot-train``'s loop, is :mod:`pacact_sb3.pretrain`'s; the keys are
LeRobot's own constants, ``lerobot.utils.constants``.)

Env observations keep LeRobot's keys (``observation.state``, ``observation.images.<camera>``,
``observation.environment_state``) with images as H x W x 3 uint8; :func:`observation_to_batch` turns them
into the batch LeRobot's processors expect, once, for every consumer. A checkpoint is LeRobot's own layout
(``config.json``, ``model.safetensors``, ``policy_{pre,post}processor.json`` and their state files), so
``ACTPolicy.from_pretrained`` and ``make_pre_post_processors`` read what this package writes and vice versa;
:func:`resolve_checkpoint` also finds it inside the folders ``lerobot-train`` writes.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_IMAGES, OBS_STATE

if TYPE_CHECKING:
    import gymnasium as gym
    from lerobot.configs.types import PolicyFeature
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.processor import PolicyProcessorPipeline

OBS_IMAGES_PREFIX = OBS_IMAGES + "."  # camera keys: observation.images.<camera>
# Recorded as data (force-safety statistics), never a policy input: the paper's ACT sees no force. LeRobot's
# trainer lists it in input_features all the same, and ACT ignores it (see act_read_features).
NON_POLICY_FEATURES = ("observation.force",)
CHECKPOINT_FILES = (
    "config.json",
    "model.safetensors",
    "policy_preprocessor.json",
    "policy_postprocessor.json",
)


# ------------------------------------------------------------------------------------------ observations
def observation_to_batch(observation: Mapping[str, Any], device: str | torch.device = "cpu") -> dict[str, torch.Tensor]:
    """Convert one raw env observation into a LeRobot policy batch of size 1.

    Same conversion as LeRobot's ``lerobot.envs.utils.preprocess_observation``: images H x W x 3 uint8 become
    float32 1 x 3 x H x W in [0, 1]; vectors become float32 1 x D. Keys are kept (they already are LeRobot's).
    Already batched inputs (B x H x W x 3, B x D) keep their batch dimension.

    :param observation: the env's observation dict.
    :param device: device of the returned tensors.
    :return: ``{key: tensor}`` ready for the policy preprocessor.
    """
    batch: dict[str, torch.Tensor] = {}
    for key, value in observation.items():
        tensor = torch.as_tensor(np.asarray(value))
        if key.startswith(OBS_IMAGES_PREFIX):
            if tensor.dtype != torch.uint8 or tensor.shape[-1] != 3 or tensor.ndim not in (3, 4):
                raise ValueError(f"{key}: expected an H x W x 3 uint8 image, got {tuple(tensor.shape)} {tensor.dtype}")
            tensor = tensor.unsqueeze(0) if tensor.ndim == 3 else tensor
            tensor = tensor.permute(0, 3, 1, 2).to(torch.float32).div_(255.0).contiguous()
        else:
            tensor = tensor.to(torch.float32)
            tensor = tensor.unsqueeze(0) if tensor.ndim == 1 else tensor
        batch[key] = tensor.to(device)
    return batch


def normalize_observation(normalizer, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """A batch through a checkpoint's ``NormalizerProcessorStep``: LeRobot's own transform, by its public step
    call on a transition that holds only the observation."""
    from lerobot.processor import TransitionKey, create_transition

    return normalizer(create_transition(observation=batch))[TransitionKey.OBSERVATION]


def unnormalize_action(unnormalizer, action: torch.Tensor) -> torch.Tensor:
    """Normalised actions back to env units by a checkpoint's ``UnnormalizerProcessorStep`` (its public step call
    on a transition that holds only the action)."""
    from lerobot.processor import TransitionKey, create_transition

    return unnormalizer(create_transition(action=action))[TransitionKey.ACTION]


# -------------------------------------------------------------------------------------------- features
def policy_features_from_dataset(
    dataset_features: Mapping[str, dict], images: bool = True, environment_state: bool = True
) -> tuple[dict[str, PolicyFeature], dict[str, PolicyFeature]]:
    """Split a dataset's features into ACT inputs and outputs (via LeRobot's ``dataset_to_policy_features``).

    ``observation.force`` is never an input. ACT needs ``observation.state`` and at least one camera or
    ``observation.environment_state``.

    :param dataset_features: ``LeRobotDatasetMetadata.features``.
    :param images: use the dataset's cameras as inputs (if it has any).
    :param environment_state: use ``observation.environment_state`` as an input (if the dataset has it).
    :return: ``(input_features, output_features)``.
    :raises ValueError: if the dataset lacks ``observation.state`` or ``action``, or leaves ACT without
        an image or environment-state input.
    """
    from lerobot.configs.types import FeatureType
    from lerobot.utils.feature_utils import dataset_to_policy_features

    features = dataset_to_policy_features(dict(dataset_features))
    for key in (OBS_STATE, ACTION):
        if key not in features:
            raise ValueError(f"the dataset has no {key!r} feature; it has {sorted(dataset_features)}")
    outputs = {k: f for k, f in features.items() if f.type is FeatureType.ACTION}
    inputs = {}
    for key, feature in features.items():
        if key in outputs or key in NON_POLICY_FEATURES:
            continue
        if feature.type is FeatureType.VISUAL and not images:
            continue
        if feature.type is FeatureType.ENV and not environment_state:
            continue
        inputs[key] = feature
    if not any(f.type in (FeatureType.VISUAL, FeatureType.ENV) for f in inputs.values()):
        available = [k for k, f in features.items() if f.type in (FeatureType.VISUAL, FeatureType.ENV)]
        raise ValueError(
            "ACT needs at least one camera or 'observation.environment_state' as input; with "
            f"images={images}, environment_state={environment_state} none is left (dataset has {available})"
        )
    return inputs, outputs


def act_read_features(config) -> dict[str, PolicyFeature]:
    """The input features ACT's model reads: ``observation.state``, ``observation.environment_state`` and the
    cameras (``ACTConfig.robot_state_feature``, ``env_state_feature``, ``image_features``).

    ``lerobot-train`` puts every ``observation.*`` feature of its dataset into ``input_features``, the F/T reading
    ``observation.force`` included, but ACT feeds only these three kinds to its encoder (its preprocessor
    normalises the rest if present and skips it if absent), so an env need not provide the others.

    :param config: an ``ACTConfig``.
    :return: ``{key: feature}``, a subset of ``config.input_features``.
    """
    read = set(config.image_features)
    if config.robot_state_feature is not None:
        read.add(OBS_STATE)
    if config.env_state_feature is not None:
        read.add(OBS_ENV_STATE)
    return {key: feature for key, feature in config.input_features.items() if key in read}


def env_kwargs_from_features(input_features: Mapping[str, PolicyFeature]) -> dict[str, Any]:
    """Metal Touch constructor arguments that produce the observations a policy was trained on.

    :param input_features: ``policy.config.input_features``.
    :return: ``{"cameras": (...), "environment_state": bool}`` plus ``"image_size"`` when there are cameras and
        ``"progress_state": True`` for a Metal Touch policy (6 joints) whose environment state has 7 values,
        ``"handle_state": True`` for a Square Assembly policy (state 9) whose environment state has 10.
    """
    cameras = tuple(k.removeprefix(OBS_IMAGES_PREFIX) for k in input_features if k.startswith(OBS_IMAGES_PREFIX))
    kwargs: dict[str, Any] = {"cameras": cameras, "environment_state": OBS_ENV_STATE in input_features}
    metal_touch = OBS_STATE in input_features and tuple(input_features[OBS_STATE].shape) == (6,)  # Square: 9
    if metal_touch and OBS_ENV_STATE in input_features and tuple(input_features[OBS_ENV_STATE].shape) == (7,):
        kwargs["progress_state"] = True  # the part's position + the four regions' touched flags
    square = OBS_STATE in input_features and tuple(input_features[OBS_STATE].shape) == (9,)
    if square and OBS_ENV_STATE in input_features and tuple(input_features[OBS_ENV_STATE].shape) == (10,):
        kwargs["handle_state"] = True  # the nut's pose + the handle's position relative to the end effector
    if cameras:
        sizes = {tuple(input_features[OBS_IMAGES_PREFIX + c].shape[1:]) for c in cameras}
        (size,) = sizes  # ACT needs all cameras at one shape
        if size[0] != size[1]:
            raise ValueError(f"Metal Touch renders square images; the policy expects {size}")
        kwargs["image_size"] = int(size[0])
    return kwargs


def rendering_settings(folder: str | os.PathLike) -> dict[str, bool]:
    """How the frames of a dataset (its ``meta/``) or of a checkpoint's training data were rendered:
    ``{"visual_meshes": bool}``. A checkpoint from ``lerobot-train`` is read through its ``train_config.json``
    (the dataset's ``meta/``, if that folder is still there); the envs' default (False) when nothing says."""
    from pacact_envs.recording import RENDERING_FILE

    folder = Path(folder)
    candidates = [folder / RENDERING_FILE, folder / "meta" / RENDERING_FILE]
    train_config = folder / "train_config.json"
    if train_config.exists():
        root = (json.loads(train_config.read_text()).get("dataset") or {}).get("root")
        if root:
            candidates.append(Path(root).expanduser() / "meta" / RENDERING_FILE)
    for path in candidates:
        if path.exists():
            return {"visual_meshes": bool(json.loads(path.read_text())["visual_meshes"])}
    return {"visual_meshes": False}


def checkpoint_env_kwargs(input_features: Mapping[str, PolicyFeature], folder: str | os.PathLike | None) -> dict:
    """Env constructor arguments for a checkpoint: :func:`env_kwargs_from_features` plus, for a vision policy,
    the rendering its dataset was recorded with (:func:`rendering_settings`)."""
    kwargs = env_kwargs_from_features(input_features)
    if kwargs["cameras"] and folder is not None:
        kwargs.update(rendering_settings(folder))
    return kwargs


def model_env_kwargs(policy) -> dict:
    """Env constructor arguments for a PAC-ACT policy (:class:`~pacact_sb3.ACTActorCriticPolicy`): those of its
    ACT's features plus, for a vision policy, the rendering it was post-trained with (``policy.rendering``)."""
    kwargs = env_kwargs_from_features(policy.lerobot_config.input_features)
    return {**kwargs, **policy.rendering} if kwargs["cameras"] else kwargs


def check_rendering(checkpoint: str | os.PathLike, env_kwargs: Mapping[str, Any]) -> None:
    """Refuse to post-train a vision policy on frames rendered unlike those it was pretrained on.

    :raises ValueError: naming ``visual_meshes`` and both values.
    """
    config = json.loads((Path(checkpoint) / "config.json").read_text())
    if not any(key.startswith(OBS_IMAGES_PREFIX) for key in config.get("input_features", {})):
        return
    want, got = rendering_settings(checkpoint)["visual_meshes"], bool(env_kwargs.get("visual_meshes", False))
    if want != got:
        raise ValueError(f"{checkpoint} was pretrained on frames rendered with visual_meshes={want}, but the env "
                         f"would render visual_meshes={got}: set env_kwargs visual_meshes: {want}, or pretrain on "
                         f"a dataset recorded with visual_meshes={got} (`pacact collect --visual-meshes`)")


def _env_feature_shapes(env: gym.Env) -> dict[str, tuple[int, ...]]:
    """Observation/action shapes of an env in LeRobot's policy convention (images C x H x W)."""
    shapes = {}
    for key, space in env.observation_space.spaces.items():
        shape = tuple(space.shape)
        shapes[key] = (shape[2], shape[0], shape[1]) if key.startswith(OBS_IMAGES_PREFIX) else shape
    shapes[ACTION] = tuple(env.action_space.shape)
    return shapes


def check_features_fit_env(
    input_features: Mapping[str, PolicyFeature], output_features: Mapping[str, PolicyFeature], env: gym.Env
) -> None:
    """Check that every policy input exists in the env's observations and the action shapes agree.

    :param input_features: ``policy.config.input_features``.
    :param output_features: ``policy.config.output_features``.
    :param env: the (possibly wrapped) env the policy is to run in.
    :raises ValueError: naming the first missing or mismatching key.
    """
    env_shapes = _env_feature_shapes(env)
    for key, feature in {**input_features, **output_features}.items():
        if key not in env_shapes:
            raise ValueError(
                f"the policy needs {key!r} but the env does not provide it (env has {sorted(env_shapes)}); "
                f"make the env with {env_kwargs_from_features(input_features)}"
            )
        if tuple(feature.shape) != env_shapes[key]:
            other = " (this policy was trained for another env)" if key in (ACTION, OBS_STATE) else ""
            raise ValueError(
                f"{key!r}: the policy expects shape {tuple(feature.shape)}, the env gives {env_shapes[key]}{other}"
            )


def check_dataset_folder(root: str | os.PathLike) -> None:
    """Check that a local LeRobotDataset (v3) folder is complete before anything reads it (LeRobot would look for
    the missing parts on the hub and fail with an "offline mode" error).

    :param root: the dataset folder.
    :raises FileNotFoundError: naming the folder and what is missing from it.
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"dataset folder {root} does not exist" if not root.exists() else
                                f"dataset {root} is not a folder")
    missing = [name for name in ("meta/info.json", "meta/stats.json", "meta/tasks.parquet")
               if not (root / name).is_file()]
    if not any((root / "meta" / "episodes").glob("*/*.parquet")):
        missing.append("meta/episodes/*/*.parquet")
    if not any((root / "data").glob("*/*.parquet")):
        missing.append("data/*/*.parquet")
    if (root / "meta" / "info.json").is_file():
        features = json.loads((root / "meta" / "info.json").read_text()).get("features", {})
        missing += [f"videos/{key}/*/*.mp4" for key, feature in features.items()
                    if feature.get("dtype") == "video" and not any((root / "videos" / key).glob("*/*.mp4"))]
    if missing:
        raise FileNotFoundError(f"dataset folder {root} is incomplete (not a LeRobot dataset?): missing "
                                f"{', '.join(missing)}")


def check_dataset_matches_env(
    dataset_meta: LeRobotDatasetMetadata, env_id: str, env_kwargs: Mapping[str, Any] | None = None
) -> None:
    """Check that a dataset was recorded from (an env configured like) ``env_id``.

    The observation keys (``observation.force`` aside) must be the same on both sides with equal shapes
    (cameras included), as must the action; if the env names its task, the dataset must hold that task.

    :param dataset_meta: the dataset's ``LeRobotDatasetMetadata``.
    :param env_id: gymnasium id, made with ``env_kwargs``.
    :param env_kwargs: env constructor arguments (cameras, image_size, environment_state, ...).
    :raises ValueError: naming the first mismatching key.
    """
    import gymnasium as gym
    from lerobot.utils.feature_utils import dataset_to_policy_features

    env = gym.make(env_id, **dict(env_kwargs or {}))
    try:
        env_shapes = _env_feature_shapes(env)
        task = getattr(getattr(env.unwrapped, "task", None), "description", None)
    finally:
        env.close()
    data = {
        k: tuple(f.shape)
        for k, f in dataset_to_policy_features(dict(dataset_meta.features)).items()
        if k not in NON_POLICY_FEATURES
    }
    for key in sorted(set(data) | set(env_shapes)):
        if key not in env_shapes:
            raise ValueError(f"dataset feature {key!r} is not in the observations of {env_id} {dict(env_kwargs or {})}")
        if key not in data:
            raise ValueError(f"{env_id} observes {key!r} but the dataset has no such feature")
        if data[key] != env_shapes[key]:
            raise ValueError(f"{key!r}: dataset shape {data[key]} != {env_id} shape {env_shapes[key]} (C x H x W)")
    tasks = list(dataset_meta.tasks.index)
    if task is not None and task not in tasks:
        raise ValueError(f"'task': the dataset holds {tasks}, {env_id} is {task!r}")


# ----------------------------------------------------------------------------------------- checkpoints
def resolve_checkpoint(path: str | os.PathLike) -> Path:
    """The checkpoint folder (the one holding ``config.json``) that ``path`` names.

    Accepts a checkpoint folder itself, and the layout ``lerobot-train`` writes: its ``--output_dir``
    (→ ``checkpoints/last/pretrained_model``), ``checkpoints/<step>`` or ``checkpoints/last``
    (→ ``pretrained_model``).

    :raises FileNotFoundError: naming the folders that were looked in.
    """
    path = Path(path).expanduser()
    candidates = [path, path / "pretrained_model", path / "checkpoints" / "last" / "pretrained_model"]
    for candidate in candidates:
        if (candidate / "config.json").is_file():
            return candidate
    if not path.exists():
        raise FileNotFoundError(f"no checkpoint at {path}: the path does not exist")
    raise FileNotFoundError(
        f"{path} is not a LeRobot checkpoint: no config.json in {', '.join(str(c) for c in candidates)}")


def checkpoint_digest(path: str | os.PathLike) -> str:
    """SHA-256 over a checkpoint's weights and processor states (its ``*.safetensors`` files, by name): equal
    digests, equal pretrained policy. Config and JSON files are left out (a device field may differ)."""
    import hashlib

    digest = hashlib.sha256()
    for file in sorted(Path(path).glob("*.safetensors")):
        digest.update(file.name.encode())
        with file.open("rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
    return digest.hexdigest()


def load_act_checkpoint(
    path: str | os.PathLike, device: str = "cpu"
) -> tuple[ACTPolicy, PolicyProcessorPipeline, PolicyProcessorPipeline]:
    """Load an ACT policy and its pre/post-processors from a LeRobot checkpoint directory, offline.

    Use as ``action = postprocessor(policy.select_action(preprocessor(observation_to_batch(obs))))``.

    :param path: checkpoint directory (as written by :func:`save_act_checkpoint`, or anything of
        ``lerobot-train``'s that :func:`resolve_checkpoint` accepts).
    :param device: device of the policy and of the preprocessor's output.
    :return: ``(policy, preprocessor, postprocessor)``; the policy is in eval mode.
    :raises FileNotFoundError: if ``path`` is not a complete checkpoint.
    :raises ValueError: if the weights do not have the shapes ``config.json`` describes.
    """
    from lerobot.configs.policies import PreTrainedConfig
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.factory import make_pre_post_processors

    path = resolve_checkpoint(path)
    missing = [name for name in CHECKPOINT_FILES if not (path / name).is_file()]
    if missing:
        raise FileNotFoundError(f"{path} is not a LeRobot ACT checkpoint: missing {missing}")
    config = PreTrainedConfig.from_pretrained(path, local_files_only=True)
    if config.type != "act":
        raise ValueError(f"{path} holds a {config.type!r} policy, not ACT: PAC-ACT post-trains ACT (lerobot-train "
                         "--policy.type=act)")
    config.device = device
    # The weights come from model.safetensors: never ask torchvision for ImageNet weights (no network here).
    config.pretrained_backbone_weights = None
    try:
        policy = ACTPolicy.from_pretrained(path, config=config, local_files_only=True)
    except RuntimeError as err:
        if "size mismatch" not in str(err):
            raise
        first = next(line.strip() for line in str(err).splitlines() if "size mismatch" in line)
        raise ValueError(f"{path}: config.json and model.safetensors disagree (was config.json edited?): "
                         f"{first}") from err
    preprocessor, postprocessor = make_pre_post_processors(
        config, pretrained_path=str(path), preprocessor_overrides={"device_processor": {"device": device}}
    )
    return policy, preprocessor, postprocessor


def check_n_action_steps(n_action_steps: int, chunk_size: int) -> None:
    """:raises ValueError: unless 1 <= ``n_action_steps`` <= ``chunk_size`` (actions LeRobot executes per chunk)."""
    if not 1 <= n_action_steps <= chunk_size:
        raise ValueError(f"n_action_steps must be in [1, {chunk_size}] (the checkpoint's chunk_size), got "
                         f"{n_action_steps}")


def reconfigure_execution(
    checkpoint: str | os.PathLike,
    out_dir: str | os.PathLike,
    n_action_steps: int,
    temporal_ensemble_coeff: float | None = None,
    overwrite: bool = False,
) -> Path:
    """Write a copy of a LeRobot ACT checkpoint that LeRobot runs with another execution: ``n_action_steps``
    actions per predicted chunk before it replans, or (``temporal_ensemble_coeff``, with ``n_action_steps`` 1) a
    chunk every step, the overlapping predictions averaged. Weights, processors and rendering settings unchanged
    (the device fields read ``cpu``, as in every checkpoint this package writes).

    :param checkpoint: the source (anything :func:`resolve_checkpoint` accepts).
    :param out_dir: checkpoint directory to create (atomically, as :func:`save_act_checkpoint`).
    :param n_action_steps: in [1, the checkpoint's ``chunk_size``].
    :param temporal_ensemble_coeff: LeRobot's ACT temporal-ensembling weight (its default 0.01), or None.
    :param overwrite: replace an existing checkpoint at ``out_dir``.
    :return: ``out_dir``.
    :raises ValueError: for an ``n_action_steps`` outside the range, or temporal ensembling with more than 1;
        nothing is written.
    """
    import dataclasses

    from pacact_envs.recording import RENDERING_FILE

    source = resolve_checkpoint(checkpoint)
    policy, preprocessor, postprocessor = load_act_checkpoint(source)
    check_n_action_steps(n_action_steps, policy.config.chunk_size)
    if temporal_ensemble_coeff is not None and n_action_steps != 1:
        raise ValueError("temporal ensembling predicts a chunk every step: it needs n_action_steps 1, got "
                         f"{n_action_steps}")
    policy.config = dataclasses.replace(policy.config, n_action_steps=n_action_steps,
                                        temporal_ensemble_coeff=temporal_ensemble_coeff)
    rendering = source / RENDERING_FILE
    extra = {RENDERING_FILE: rendering.read_text()} if rendering.is_file() else {}
    return save_act_checkpoint(policy, preprocessor, postprocessor, out_dir, overwrite=overwrite, extra_files=extra)


def check_replaceable(out_dir: str | os.PathLike) -> None:
    """Allow ``overwrite`` of ``out_dir`` only if it is a LeRobot checkpoint (``config.json`` +
    ``model.safetensors``) or absent: never a plain file, a dataset or a folder of anything else.

    :raises FileExistsError: naming what is there.
    """
    out_dir = Path(out_dir)
    if not (out_dir.exists() or out_dir.is_symlink()):
        return
    if out_dir.is_dir() and not out_dir.is_symlink() and all((out_dir / f).is_file() for f in CHECKPOINT_FILES[:2]):
        return
    what = ("a file" if out_dir.is_file() else "a symlink" if out_dir.is_symlink()
            else "a LeRobot dataset" if (out_dir / "meta" / "info.json").is_file()
            else "an empty folder" if not any(out_dir.iterdir()) else "a folder that is not a LeRobot checkpoint")
    raise FileExistsError(f"{out_dir} is {what}: --overwrite replaces only a LeRobot checkpoint (config.json + "
                          "model.safetensors); choose another output or remove it yourself")


def save_act_checkpoint(
    policy: ACTPolicy,
    preprocessor: PolicyProcessorPipeline,
    postprocessor: PolicyProcessorPipeline,
    out_dir: str | os.PathLike,
    overwrite: bool = False,
    extra_files: Mapping[str, str] | None = None,
) -> Path:
    """Write a LeRobot checkpoint directory atomically: into a temporary sibling, then renamed.

    A crash leaves at most a hidden ``.<name>.tmp-*`` folder, never a half-written ``out_dir``.

    :param policy: the policy (``policy.save_pretrained``: ``config.json`` + ``model.safetensors``).
    :param preprocessor: saved as ``policy_preprocessor.json`` + state files.
    :param postprocessor: saved as ``policy_postprocessor.json`` + state files.
    :param out_dir: checkpoint directory to create.
    :param overwrite: replace an existing checkpoint at ``out_dir`` (only once the new one is complete).
    :param extra_files: ``{file name: text}`` written beside the checkpoint files.
    :return: ``out_dir``.
    :raises FileExistsError: if ``out_dir`` exists and ``overwrite`` is False, or is not a checkpoint.
    """
    out_dir = Path(out_dir).expanduser().absolute()
    if out_dir.exists() and not overwrite:
        raise FileExistsError(f"{out_dir} already exists; pass overwrite=True to replace it")
    check_replaceable(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=out_dir.parent))
    try:
        policy.save_pretrained(staging)
        preprocessor.save_pretrained(staging)
        postprocessor.save_pretrained(staging)
        for name, text in (extra_files or {}).items():
            (staging / name).write_text(text)
        old = None
        if out_dir.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.old-", dir=out_dir.parent))
            out_dir.rename(old / "checkpoint")
        try:
            staging.rename(out_dir)
        except BaseException:
            if old is not None:
                (old / "checkpoint").rename(out_dir)  # put the previous checkpoint back
            raise
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return out_dir
