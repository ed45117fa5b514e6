"""The deployed actor as one ONNX graph: raw observation in, env-unit chunk out, run by ONNX Runtime.

:func:`export_onnx` writes ``actor.onnx`` and ``actor.json`` (its inputs, output, c and the env settings it
was trained with) from a PAC-ACT zip or a LeRobot ACT checkpoint. The graph holds the checkpoint's
normalisation (LeRobot's own transforms, traced), the deterministic actor μ_θ(s) of Eq. (4) and the action
unnormalisation; the ResNet's frozen batch norms are folded into its convolutions and every camera goes
through the backbone in one batch (LeRobot runs it once per camera). Both are exact up to float rounding.

Inputs are named by observation key and take what the env gives, with a leading batch dimension:
``observation.state`` float32 (B, D), ``observation.images.<camera>`` uint8 (B, H, W, 3). The output ``action``
is float32 (B, c·d_a). :class:`OnnxRunner` runs the file through :func:`~pacact_sb3.evaluation.rollout.evaluate`.
"""

from __future__ import annotations

import copy
import json
import os
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import Tensor, nn

from .lerobot_bridge import (
    OBS_IMAGES_PREFIX,
    checkpoint_env_kwargs,
    model_env_kwargs,
    resolve_checkpoint,
    unnormalize_action,
)
from .networks import ACTChunkActor, build_actor, predict_chunk
from .pac_ppo import PACPPO

FORMAT = "pacact-onnx-actor/1"
OPSET = 17


def fold_frozen_batch_norms(module: nn.Module) -> nn.Module:
    """Fold every ``bn<i>`` into its ``conv<i>`` (and ResNet's ``downsample`` pairs), in place: conv weights
    scaled by γ/√(var+ε), a bias of β − mean·γ/√(var+ε), the norm replaced by an identity."""
    from torchvision.ops.misc import FrozenBatchNorm2d

    def fold(conv: nn.Conv2d, bn: FrozenBatchNorm2d) -> nn.Conv2d:
        scale = bn.weight * (bn.running_var + bn.eps).rsqrt()
        fused = nn.Conv2d(conv.in_channels, conv.out_channels, conv.kernel_size, conv.stride, conv.padding,
                          conv.dilation, conv.groups, bias=True)
        bias = conv.bias if conv.bias is not None else torch.zeros_like(bn.running_mean)
        with torch.no_grad():
            fused.weight.copy_(conv.weight * scale[:, None, None, None])
            fused.bias.copy_((bias - bn.running_mean) * scale + bn.bias)
        return fused

    for parent in module.modules():
        for i in (1, 2, 3):
            conv, bn = getattr(parent, f"conv{i}", None), getattr(parent, f"bn{i}", None)
            if isinstance(conv, nn.Conv2d) and isinstance(bn, FrozenBatchNorm2d):
                setattr(parent, f"conv{i}", fold(conv, bn))
                setattr(parent, f"bn{i}", nn.Identity())
        downsample = getattr(parent, "downsample", None)
        if isinstance(downsample, nn.Sequential) and isinstance(downsample[-1], FrozenBatchNorm2d):
            parent.downsample = nn.Sequential(fold(downsample[0], downsample[1]), nn.Identity())
    return module


class DeployedActor(nn.Module):
    """μ_θ(s) for deployment: the actor's normalisation and ACT, batch norms folded, cameras in one backbone call,
    the ResNet in channels-last memory (all exact).

    :param actor: an :class:`~pacact_sb3.networks.ACTChunkActor` (copied; without the CVAE).
    :param bf16: run the forward under CPU bfloat16 autocast (AMX / AVX-512 BF16 matrix units). Not exact: a
        separate, labelled option (``pacact eval --bf16``); its measured error is in the README, "Deployed actor".
        The ONNX export is always float32.
    """

    def __init__(self, actor: ACTChunkActor, bf16: bool = False) -> None:
        super().__init__()
        if actor.keep_cvae:
            raise ValueError("the deployed actor is deterministic: export a model without keep_cvae")
        self.act = copy.deepcopy(actor.act).eval()
        if hasattr(self.act, "backbone"):
            fold_frozen_batch_norms(self.act.backbone).to(memory_format=torch.channels_last)
        self.inputs, self.unnormalizer, self.n_action_steps = actor.inputs, actor.unnormalizer, actor.n_action_steps
        self.keys = list(actor.inputs.keys)
        self.bf16 = bf16

    def forward(self, *observations: Tensor) -> Tensor:
        batch = self.inputs(dict(zip(self.keys, observations, strict=True)))
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=self.bf16):
            actions = predict_chunk(self.act, batch, self.n_action_steps, one_backbone_call=True).float()
        return unnormalize_action(self.unnormalizer, actions).flatten(1)  # env units


def _actor_source(model: str | os.PathLike) -> tuple[ACTChunkActor, dict[str, Any], str]:
    """The actor, env settings and a label of a PAC-ACT zip or a LeRobot checkpoint (c = its n_action_steps)."""
    path = Path(model)
    if path.suffix == ".zip":
        if not path.is_file():
            raise FileNotFoundError(f"no PAC-ACT model at {path}")
        policy = PACPPO.load(path, device="cpu").policy
        return policy.actor, model_env_kwargs(policy), str(path)
    folder = resolve_checkpoint(path)
    actor, policy, _, _ = build_actor(folder, _n_action_steps(folder))
    return actor, checkpoint_env_kwargs(policy.config.input_features, folder), str(folder)


def _n_action_steps(folder: Path) -> int:
    return int(json.loads((folder / "config.json").read_text())["n_action_steps"])


def _example_inputs(actor: ACTChunkActor) -> list[Tensor]:
    config = actor.config
    examples = []
    for key in actor.inputs.keys:
        shape = tuple(config.input_features[key].shape)
        if key.startswith(OBS_IMAGES_PREFIX):
            examples.append(torch.zeros(1, shape[1], shape[2], shape[0], dtype=torch.uint8))  # env layout: H W 3
        else:
            examples.append(torch.zeros(1, *shape))
    return examples


def export_onnx(model: str | os.PathLike, out: str | os.PathLike, overwrite: bool = False) -> Path:
    """Write the deployed actor of ``model`` as ``out`` (an ``.onnx`` file) and its description beside it
    (``out`` with ``.json``).

    :param model: a PAC-ACT ``.zip``, or a LeRobot ACT checkpoint (its first ``n_action_steps`` actions).
    :param out: the ``.onnx`` path to write.
    :param overwrite: replace an existing ONNX actor (never any other file).
    :return: ``out``.
    :raises FileExistsError: if ``out`` or its JSON exists (and ``overwrite`` is off, or it is not ours).
    """
    out = Path(out)
    meta_path = out.with_suffix(".json")
    if out.suffix != ".onnx":
        raise ValueError(f"--out must name an .onnx file, got {out}")
    for path in (out, meta_path):
        if path.exists() and not overwrite:
            raise FileExistsError(f"{path} already exists; pass overwrite=True (--overwrite) to replace it")
    if meta_path.exists() and json.loads(meta_path.read_text()).get("format") != FORMAT:
        raise FileExistsError(f"{meta_path} is not a pacact ONNX actor description: refusing to overwrite it")
    actor, env_kwargs, source = _actor_source(model)
    deployed = DeployedActor(actor).eval()
    examples = _example_inputs(actor)
    names = deployed.keys
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore", torch.jit.TracerWarning)  # shape-dependent Python branches, fixed as traced
        warnings.simplefilter("ignore", DeprecationWarning)  # TorchScript exporter (dynamo needs onnxscript)
        torch.onnx.export(deployed, tuple(examples), tmp, input_names=names, output_names=["action"],
                          dynamic_axes={name: {0: "batch"} for name in [*names, "action"]}, opset_version=OPSET,
                          dynamo=False)
    action_dim = actor.config.action_feature.shape[0]
    meta = {
        "format": FORMAT,
        "source": source,
        "inputs": [{"name": n, "shape": ["batch", *x.shape[1:]], "dtype": str(x.dtype).removeprefix("torch.")}
                   for n, x in zip(names, examples, strict=True)],
        "output": {"name": "action", "shape": ["batch", actor.n_action_steps * action_dim], "dtype": "float32"},
        "n_action_steps": actor.n_action_steps,
        "action_dim": action_dim,
        "env_kwargs": env_kwargs,
        "opset": OPSET,
    }
    os.replace(tmp, out)
    meta_path.write_text(json.dumps(meta, indent=2))
    return out


def onnx_session(path: str | os.PathLike, threads: int | None = None):
    """An ONNX Runtime CPU session with every graph optimisation, on ``threads`` (default: torch's) threads."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.intra_op_num_threads = threads or torch.get_num_threads()
    options.inter_op_num_threads = 1
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    return ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])


class OnnxRunner:
    """Runs an exported ONNX actor in the env like :class:`~pacact_sb3.evaluation.runners.SB3Runner`: one
    session call per c control steps, the chunk executed action by action.

    :param path: the ``.onnx`` file (its ``.json`` description beside it).
    :param name: label in reports (default: the file's stem).
    """

    def __init__(self, path: str | os.PathLike, name: str | None = None) -> None:
        path = Path(path)
        meta_path = path.with_suffix(".json")
        if not meta_path.is_file():
            raise FileNotFoundError(f"{meta_path} (the description `pacact export --format onnx` writes beside "
                                    f"{path.name}) is missing")
        self.meta = json.loads(meta_path.read_text())
        self.session = onnx_session(path)
        self.name = name or path.stem
        # c: "chunk_size" in files exported before LeRobot's names (where chunk_size is K)
        self.n_action_steps = int(self.meta.get("n_action_steps", self.meta.get("chunk_size")))
        self.action_dim = int(self.meta["action_dim"])
        self._queue: list[np.ndarray] = []

    def env_kwargs(self) -> dict:
        kwargs = dict(self.meta["env_kwargs"])
        kwargs["cameras"] = tuple(kwargs["cameras"])
        return kwargs

    def check_env(self, env: gym.Env) -> None:
        """:raises ValueError: if an input is not among the env's observations or has another shape."""
        spaces_ = env.observation_space.spaces
        for spec in self.meta["inputs"]:
            name, shape = spec["name"], tuple(spec["shape"][1:])
            if name not in spaces_ or tuple(spaces_[name].shape) != shape:
                got = tuple(spaces_[name].shape) if name in spaces_ else "nothing"
                raise ValueError(f"the ONNX actor needs {name!r} of shape {shape}; the env gives {got}")
        if env.action_space.shape != (self.action_dim,):
            raise ValueError(f"the ONNX actor acts in {self.action_dim} dims, the env in {env.action_space.shape}")

    def reset(self) -> None:
        self._queue = []

    def predict(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """The (c, d_a) chunk for one raw observation."""
        feed = {spec["name"]: np.asarray(observation[spec["name"]])[None] for spec in self.meta["inputs"]}
        return self.session.run(None, feed)[0].reshape(self.n_action_steps, self.action_dim)

    def act(self, observation: dict[str, np.ndarray]) -> tuple[np.ndarray, bool]:
        decided = not self._queue
        if decided:
            self._queue = list(self.predict(observation))
        return self._queue.pop(0), decided
