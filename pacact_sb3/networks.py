"""PAC-ACT networks built from LeRobot's own ACT modules (paper: ACT-transferred Actor-Critic).

* :class:`ACTChunkActor` — the pretrained ACT (ResNet backbone, transformer encoder, decoder, action head) with
  the CVAE removed (latent fixed at zero, exactly what ``ACTPolicy.predict_action_chunk`` does), returning the
  first ``c`` of its ``K`` actions, flattened, **in env units**. It is the Gaussian mean μ_θ(s), and (frozen)
  the baseline μ_base(s).
* :class:`ACTEncoderCritic` — an independent copy of the visual encoder + transformer encoder, mean-pooled,
  then an MLP 256→256→1 (ReLU). :class:`ACTFlatDecoderCritic` is the ablation that keeps the decoder.
* :class:`ACTInputs` — raw env observation tensors → LeRobot batch, applying the checkpoint's own
  normalisation (the saved ``NormalizerProcessorStep``) exactly once.

Every network takes *raw* observations (images 0..255, H×W×3 or 3×H×W; joint angles in rad).
"""

from __future__ import annotations

import copy
import numbers
import warnings
from collections.abc import Mapping
from typing import Any

import torch
from torch import Tensor, nn

from .lerobot_bridge import (
    OBS_ENV_STATE,
    OBS_IMAGES,
    OBS_IMAGES_PREFIX,
    OBS_STATE,
    act_read_features,
    load_act_checkpoint,
    normalize_observation,
    unnormalize_action,
)


def find_normalizers(preprocessor, postprocessor):
    """The ``NormalizerProcessorStep`` of a LeRobot preprocessor and the ``UnnormalizerProcessorStep`` of its
    postprocessor (LeRobot's own transforms, reused so normalisation is bit-identical to the checkpoint's).

    :raises ValueError: if either pipeline lacks its (un)normalizer step.
    """
    from lerobot.processor import NormalizerProcessorStep, UnnormalizerProcessorStep

    norm = [s for s in preprocessor.steps if isinstance(s, NormalizerProcessorStep)]
    unnorm = [s for s in postprocessor.steps if isinstance(s, UnnormalizerProcessorStep)]
    if len(norm) != 1 or len(unnorm) != 1:
        raise ValueError("expected one NormalizerProcessorStep in the preprocessor and one "
                         f"UnnormalizerProcessorStep in the postprocessor, got {len(norm)} and {len(unnorm)}")
    return norm[0], unnorm[0]


def check_n_action_steps(n_action_steps: Any, chunk_size: int | None = None) -> int:
    """c, the actions executed per chunk (LeRobot's ``n_action_steps``), checked once for every component that
    takes it: an integer ≥ 1 and, given the checkpoint's K (LeRobot's ``chunk_size``), at most K.

    :param n_action_steps: c.
    :param chunk_size: K, the actions ACT predicts per decision (None: not known here).
    :return: c as an ``int``.
    :raises ValueError: naming what is wrong.
    """
    if isinstance(n_action_steps, bool) or not isinstance(n_action_steps, numbers.Integral) or n_action_steps < 1:
        raise ValueError(f"n_action_steps (c) must be an integer >= 1, got {n_action_steps!r}")
    if chunk_size is not None and n_action_steps > chunk_size:
        raise ValueError(f"n_action_steps c={n_action_steps} exceeds the checkpoint's chunk_size={chunk_size}: "
                         "execute fewer actions per chunk (ChunkStepWrapper n_action_steps), or pretrain with a "
                         "larger K (lerobot-train --policy.chunk_size)")
    return int(n_action_steps)


def renamed_chunk_size(n_action_steps: int | None, chunk_size: int | None, owner: str) -> int | None:
    """c given under its old name ``chunk_size`` (a YAML ``env_wrapper`` entry, a zip saved before LeRobot's names:
    ``chunk_size`` is K, ``n_action_steps`` is c): a DeprecationWarning, and that value is c.

    :param n_action_steps: c under its name.
    :param chunk_size: c under the old name, or None.
    :param owner: the class that was given it, for the message.
    :return: c.
    """
    if chunk_size is None:
        return n_action_steps
    warnings.warn(f"{owner}(chunk_size=...) is deprecated: pass n_action_steps, the executed actions per chunk "
                  "(LeRobot's name; chunk_size is ACT's K); a saved model is updated by saving it again",
                  DeprecationWarning, stacklevel=3)
    return chunk_size


class ACTInputs:
    """Raw observation tensors (as SB3 or the env give them) → the normalised batch ACT's modules expect.

    Images: 0..255 (uint8 or float), channel-last (env) or channel-first (after SB3's ``VecTransposeImage``) →
    float 3×H×W in [0, 1] (as ``lerobot_bridge.observation_to_batch``) → the checkpoint's normaliser.

    :param config: the ACT config (the inputs ACT reads select the keys: ``lerobot_bridge.act_read_features``).
    :param normalizer: the checkpoint's ``NormalizerProcessorStep``.
    """

    def __init__(self, config, normalizer) -> None:
        self.keys = list(act_read_features(config))
        self.image_keys = list(config.image_features)
        self.normalizer = normalizer

    def __call__(self, obs: Mapping[str, Tensor]) -> dict[str, Tensor]:
        batch: dict[str, Tensor] = {}
        for key in self.keys:
            x = torch.as_tensor(obs[key])
            if key in self.image_keys:
                if x.ndim == 3:
                    x = x.unsqueeze(0)
                if x.shape[-1] == 3 and x.shape[1] != 3:
                    x = x.permute(0, 3, 1, 2)
                x = x.to(torch.float32).div(255.0).contiguous()  # NCHW-contiguous: 10x faster convs on CPU
            else:
                x = x.to(torch.float32)
                x = x.unsqueeze(0) if x.ndim == 1 else x
            batch[key] = x
        batch = normalize_observation(self.normalizer, batch)
        if self.image_keys:
            batch[OBS_IMAGES] = [batch[k] for k in self.image_keys]  # as ACTPolicy does
        return batch


def strip_cvae(model: nn.Module) -> nn.Module:
    """Delete the CVAE (VAE encoder and its projections) from an ``ACT`` module; with it gone and the module in
    eval mode, ACT's forward feeds a zero latent, as LeRobot does at inference."""
    for name in ("vae_encoder", "vae_encoder_cls_embed", "vae_encoder_robot_state_input_proj",
                 "vae_encoder_action_input_proj", "vae_encoder_latent_output_proj"):
        if hasattr(model, name):
            delattr(model, name)
    if "vae_encoder_pos_enc" in model._buffers:
        del model._buffers["vae_encoder_pos_enc"]
    return model


def disable_dropout(module: nn.Module) -> nn.Module:
    """Dropout off everywhere (PPO needs π_θ(a|s) = π_old(a|s) at θ = θ_old, so the policy must be
    deterministic given s); also works if someone calls ``.train()``."""
    for m in module.modules():
        if isinstance(m, nn.Dropout):
            m.p = 0.0
        if isinstance(m, nn.MultiheadAttention):
            m.dropout = 0.0
    return module


class ACTChunkActor(nn.Module):
    """μ_θ(s): the first ``n_action_steps`` actions of ACT's chunk, flattened, in env units.

    # Eq. (4): μ_θ(s) = ACT_backbone(s): the CVAE is removed, latent z = 0 (``keep_cvae=False``)

    :param act: an ``lerobot.policies.act.modeling_act.ACT`` module (copied, never shared).
    :param config: its ``ACTConfig``.
    :param inputs: the :class:`ACTInputs` of the checkpoint.
    :param unnormalizer: the checkpoint's ``UnnormalizerProcessorStep`` (actions back to env units).
    :param n_action_steps: c, the actions executed per chunk (≤ K, ``config.chunk_size``).
    :param keep_cvae: ablation: keep the CVAE and sample z ~ N(0, I) at every forward.
    """

    def __init__(self, act: nn.Module, config, inputs: ACTInputs, unnormalizer, n_action_steps: int,
                 keep_cvae: bool = False) -> None:
        super().__init__()
        self.n_action_steps = check_n_action_steps(n_action_steps, config.chunk_size)
        self.act = copy.deepcopy(act)
        self.config, self.inputs, self.unnormalizer = config, inputs, unnormalizer
        self.keep_cvae = keep_cvae
        if keep_cvae:
            if not config.use_vae:
                raise ValueError("keep_cvae=True needs a checkpoint trained with use_vae=True")
            # Ablation: replace the zero latent that ACT.forward feeds at inference by z ~ N(0, I).
            self.act.encoder_latent_input_proj.register_forward_pre_hook(lambda _m, a: (torch.randn_like(a[0]),))
        else:
            strip_cvae(self.act)
        disable_dropout(self.act.eval())

    def train(self, mode: bool = True) -> ACTChunkActor:
        super().train(mode)
        self.act.eval()  # dropout stays off and ACT never takes its training-only CVAE branch
        return self

    def forward(self, obs: Mapping[str, Tensor]) -> Tensor:
        actions = predict_chunk(self.act, self.inputs(obs), self.n_action_steps)  # ACT.forward, first c actions only
        actions = unnormalize_action(self.unnormalizer, actions)  # back to env units (rad)
        return actions.flatten(1)

    @torch.no_grad()
    def predict(self, obs: Mapping[str, Tensor]) -> Tensor:
        """(B, c·d_a) chunk without gradients."""
        return self(obs)


def action_scale(unnormalizer, action_dim: int) -> Tensor:
    """Env units per normalised action unit, per action dimension (d_a,): the slope of the checkpoint's affine
    action unnormalisation (the action std for LeRobot's default MEAN_STD, (max − min)/2 for MIN_MAX)."""
    zero, one = torch.zeros(1, action_dim), torch.ones(1, action_dim)
    return (unnormalize_action(unnormalizer, one) - unnormalize_action(unnormalizer, zero))[0]


def encoder_inputs(act: nn.Module, batch: dict[str, Tensor], one_backbone_call: bool = False) -> tuple[Tensor, Tensor]:
    """ACT's transformer-encoder tokens and positional embeddings, both (S, B, D), for a normalised batch,
    latent = 0. Mirrors ``ACT.forward`` (lerobot 0.6.1) up to ``self.encoder``; tests check it against the model.

    :param one_backbone_call: run every camera through the ResNet in one batch (exact: its batch norms are
        frozen) instead of one call per camera as LeRobot does.
    """
    config = act.config
    state = batch[OBS_STATE]
    latent = torch.zeros(state.shape[0], config.latent_dim, dtype=state.dtype, device=state.device)
    tokens = [act.encoder_latent_input_proj(latent)]
    pos = list(act.encoder_1d_feature_pos_embed.weight.unsqueeze(1))
    if config.robot_state_feature:
        tokens.append(act.encoder_robot_state_input_proj(state))
    if config.env_state_feature:
        tokens.append(act.encoder_env_state_input_proj(batch[OBS_ENV_STATE]))
    images = batch.get(OBS_IMAGES, [])
    if one_backbone_call and len({img.shape for img in images}) == 1:
        feature_maps = act.backbone(torch.cat(images))["feature_map"].chunk(len(images))
    else:
        feature_maps = [act.backbone(img)["feature_map"] for img in images]
    for features in feature_maps:
        cam_pos = act.encoder_cam_feat_pos_embed(features).to(dtype=features.dtype)
        features = act.encoder_img_feat_input_proj(features)
        tokens.extend(list(features.flatten(2).permute(2, 0, 1)))  # (h w) b c
        pos.extend(list(cam_pos.flatten(2).permute(2, 0, 1)))
    return torch.stack(tokens, 0), torch.stack(pos, 0)


def encode_observation(act: nn.Module, batch: dict[str, Tensor], one_backbone_call: bool = False) -> Tensor:
    """ACT's transformer-encoder output (S, B, D) for a normalised batch, latent = 0."""
    tokens, pos = encoder_inputs(act, batch, one_backbone_call)
    return act.encoder(tokens, pos_embed=pos)


def predict_chunk(act: nn.Module, batch: dict[str, Tensor], n_action_steps: int | None = None,
                  one_backbone_call: bool = True) -> Tensor:
    """The first ``n_action_steps`` (default: all K) actions of ACT's chunk, (B, n, d_a) in normalised units, at
    inference (latent = 0): ``ACT.forward`` (lerobot 0.6.1) with :func:`encoder_inputs`, pinned against it by the
    tests. With one decoder layer (LeRobot's default) only n of the K query rows are decoded per sample, exactly:
    see :func:`_decode_first_rows`."""
    config = act.config
    n = config.chunk_size if n_action_steps is None else n_action_steps
    tokens, pos = encoder_inputs(act, batch, one_backbone_call)
    encoded = act.encoder(tokens, pos_embed=pos)
    if len(act.decoder.layers) == 1 and n < config.chunk_size:
        return act.action_head(_decode_first_rows(act, encoded, pos, n).transpose(0, 1))
    queries = torch.zeros(config.chunk_size, tokens.shape[1], config.dim_model, dtype=pos.dtype, device=pos.device)
    decoded = act.decoder(queries, encoded, encoder_pos_embed=pos,
                          decoder_pos_embed=act.decoder_pos_embed.weight.unsqueeze(1))
    return act.action_head(decoded.transpose(0, 1))[:, :n]


def _decode_first_rows(act: nn.Module, encoded: Tensor, encoder_pos: Tensor, n: int) -> Tensor:
    """ACT's one-layer decoder (``ACTDecoderLayer.forward`` + the final norm, lerobot 0.6.1) for the first ``n``
    query rows only, (n, B, D).

    Its input is all zeros, so the self-attention block sees only positional embeddings and parameters: it is
    the same for every observation and runs once, at batch 1, over all K rows (the first n attend to all of
    them). Everything after it (cross-attention, feed-forward, norms) works row by row, so the other K − n rows
    are never needed. Exact up to float rounding, gradients included (dropout is off in PAC-ACT's networks).
    """
    layer, config = act.decoder.layers[0], act.config
    pos = act.decoder_pos_embed.weight.unsqueeze(1)  # (K, 1, D)
    x = encoded.new_zeros(config.chunk_size, 1, config.dim_model)
    skip = x
    if layer.pre_norm:
        x = layer.norm1(x)
    x = skip + layer.dropout1(layer.self_attn(x + pos, x + pos, value=x)[0])
    if layer.pre_norm:
        skip, x = x, layer.norm2(x)
    else:
        x = layer.norm1(x)
        skip = x
    batch = encoded.shape[1]
    x, skip, pos = x[:n].expand(n, batch, -1), skip[:n].expand(n, batch, -1), pos[:n]
    x = skip + layer.dropout2(layer.multihead_attn(query=x + pos, key=encoded + encoder_pos, value=encoded)[0])
    if layer.pre_norm:
        skip, x = x, layer.norm3(x)
    else:
        x = layer.norm2(x)
        skip = x
    x = skip + layer.dropout3(layer.linear2(layer.dropout(layer.activation(layer.linear1(x)))))
    if not layer.pre_norm:
        x = layer.norm3(x)
    return act.decoder.norm(x)


def value_mlp(in_dim: int, hidden: tuple[int, ...] = (256, 256)) -> nn.Sequential:
    """Value head: Linear-ReLU per hidden layer, then Linear → 1; orthogonal init (SB3's gains) on it only."""
    layers: list[nn.Module] = []
    for width in hidden:
        layers += [nn.Linear(in_dim, width), nn.ReLU()]
        in_dim = width
    layers.append(nn.Linear(in_dim, 1))
    for layer in layers:
        if isinstance(layer, nn.Linear):
            gain = 1.0 if layer.out_features == 1 else 2**0.5
            nn.init.orthogonal_(layer.weight, gain=gain)
            nn.init.zeros_(layer.bias)
    return nn.Sequential(*layers)


class ACTEncoderCritic(nn.Module):
    """V(s) = MLP(pool(ACT_encoder(s))) with an independent copy of the visual + transformer encoder.

    # Eq. (5): V(s) = MLP(pool(ACT_encoder(s))): mean-pool over encoder tokens, MLP 256→256→1 (ReLU)
    """

    def __init__(self, act: nn.Module, inputs: ACTInputs, hidden: tuple[int, ...] = (256, 256)) -> None:
        super().__init__()
        self.act = strip_cvae(copy.deepcopy(act))
        for name in ("decoder", "decoder_pos_embed", "action_head"):
            delattr(self.act, name)
        disable_dropout(self.act.eval())
        self.inputs = inputs
        self.value_head = value_mlp(self.act.config.dim_model, hidden)

    def train(self, mode: bool = True) -> ACTEncoderCritic:
        super().train(mode)
        self.act.eval()  # dropout stays off and ACT never takes its training-only CVAE branch
        return self

    def forward(self, obs: Mapping[str, Tensor]) -> Tensor:
        encoded = encode_observation(self.act, self.inputs(obs))  # (S, B, D)
        return self.value_head(encoded.mean(dim=0))


class ACTFlatDecoderCritic(nn.Module):
    """Ablation ``critic="flat_decoder"``: a full ACT copy (decoder kept); the decoded K×d_a sequence
    (normalised units) is flattened into the value MLP."""

    def __init__(self, act: nn.Module, inputs: ACTInputs, hidden: tuple[int, ...] = (256, 256)) -> None:
        super().__init__()
        self.act = disable_dropout(strip_cvae(copy.deepcopy(act)).eval())
        self.inputs = inputs
        config = self.act.config
        self.value_head = value_mlp(config.chunk_size * config.action_feature.shape[0], hidden)

    def train(self, mode: bool = True) -> ACTFlatDecoderCritic:
        super().train(mode)
        self.act.eval()  # dropout stays off and ACT never takes its training-only CVAE branch
        return self

    def forward(self, obs: Mapping[str, Tensor]) -> Tensor:
        return self.value_head(self.act(self.inputs(obs))[0].flatten(1))


# ------------------------------------------------------------------------------------------ construction
def load_act(source, dataset_stats: Mapping | None = None):
    """``(policy, preprocessor, postprocessor)`` from a checkpoint dir, a ``(policy, pre, post)`` tuple, a bare
    ``ACTConfig`` (random weights; processors from ``dataset_stats`` or identity) or an ``ACTPolicy`` alone
    (identity normalisation)."""
    from lerobot.policies.act.configuration_act import ACTConfig
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.factory import make_pre_post_processors

    if isinstance(source, tuple) and len(source) == 3:
        return source
    if isinstance(source, ACTConfig | ACTPolicy):
        policy = source if isinstance(source, ACTPolicy) else ACTPolicy(copy.deepcopy(source))
        pre, post = make_pre_post_processors(policy.config, dataset_stats=dataset_stats)
        return policy, pre, post
    return load_act_checkpoint(source, device="cpu")


def check_act_fits(config, observation_space) -> None:
    """Clear construction errors: the observation keys and shapes the checkpoint reads.

    :param config: the checkpoint's ``ACTConfig``.
    :param observation_space: the env's ``spaces.Dict`` (images channel-last or channel-first).
    :raises ValueError: naming what does not fit.
    """
    spaces_ = getattr(observation_space, "spaces", None)
    if spaces_ is None:
        raise ValueError(f"ACT needs a Dict observation space with LeRobot keys, got {observation_space}")
    for key, feature in act_read_features(config).items():
        if key not in spaces_:
            raise ValueError(f"the checkpoint needs observation {key!r} but the env does not provide it "
                             f"(env has {sorted(spaces_)})")
        shape, want = tuple(spaces_[key].shape), tuple(feature.shape)
        if key.startswith(OBS_IMAGES_PREFIX):
            ok = shape == want or shape == (want[1], want[2], want[0])
        else:
            ok = shape == want
        if not ok:
            raise ValueError(f"{key!r}: the checkpoint expects shape {want} (C x H x W for images), env gives {shape}")


def build_actor(source, n_action_steps: int, keep_cvae: bool = False, dataset_stats: Mapping | None = None):
    """:class:`ACTChunkActor` + what it was built from: ``(actor, policy, preprocessor, postprocessor)``."""
    policy, pre, post = load_act(source, dataset_stats)
    norm, unnorm = find_normalizers(pre, post)
    actor = ACTChunkActor(policy.model, policy.config, ACTInputs(policy.config, norm), unnorm, n_action_steps,
                          keep_cvae)
    return actor, policy, pre, post


def frozen(module: nn.Module, optimize: bool = True) -> nn.Module:
    """The never-trained baseline: no gradients, eval mode; its ResNet backbone TorchScript-frozen for inference.

    ``torch.jit.freeze`` + ``optimize_for_inference`` (weights folded as constants, oneDNN convs) made the
    baseline's forward ~25% faster on 2 CPU cores (96 px, two cameras, batch 4); outputs differ by ~1e-7 rad.
    """
    for p in module.parameters():
        p.requires_grad_(False)
    module.eval()
    act = getattr(module, "act", None)
    if optimize and isinstance(act, nn.Module) and hasattr(act, "backbone"):
        shape = next(iter(act.config.image_features.values())).shape
        example = torch.zeros(1, *shape)
        try:
            with torch.no_grad():
                traced = torch.jit.trace(act.backbone, example, strict=False)
                act.backbone = torch.jit.optimize_for_inference(torch.jit.freeze(traced))
        except Exception as err:  # pragma: no cover - fall back to eager on exotic backbones
            warnings.warn(f"baseline backbone kept in eager mode ({err})", stacklevel=2)
    return module
