"""ACTActorCriticPolicy: SB3 actor-critic whose actor is a pretrained LeRobot ACT (paper: ACT-transferred
Actor-Critic).

π_θ(a|s) = N(μ_θ(s), diag(σ²)) over the flattened c·d_a chunk, with μ_θ(s) the first c actions of the ACT
chunk in **env units** (rad for Metal Touch's absolute joint targets). With ``noise_space="env"`` (default)
**σ is in env units too**: log σ = −5.5 means σ ≈ 4.1·10⁻³ rad on every joint. With ``noise_space="normalized"``
σ is in the checkpoint's normalised action units: dimension i gets σ·s_i, s_i the slope of the checkpoint's
action unnormalisation (the demonstrations' action std), so joints the demonstrations hardly move get little
noise. log σ is state-independent and learnable (SB3's ``log_std``); the per-dimension scale is fixed.

A saved model stands alone: the policy's constructor arguments that SB3 pickles into the zip hold the
checkpoint's ``ACTConfig`` and its LeRobot processors (normalisation statistics), not the folder's path, so it
loads and predicts with the checkpoint folder moved or gone (:meth:`ACTActorCriticPolicy.standalone_kwargs`).
The folder stays referenced by ``pretrained_ref`` (absolute path + a digest of its weights) for what needs the
pretrained weights themselves: PACPPO's frozen baseline.

The policy consumes raw env observations (as SB3 stores them: uint8 images, channel-last or transposed by
``VecTransposeImage``) and applies the checkpoint's LeRobot normalisation once, inside the networks
(``normalize_images`` is off: SB3 never divides by 255 itself). SB3's orthogonal init is never applied to
ACT's weights (``_build`` is replaced); only the new value head gets it. Dropout is off in actor and critic
(PPO's ratio must be exactly 1 at θ_old).
"""

from __future__ import annotations

import copy
import os
from collections.abc import Mapping
from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.distributions import DiagGaussianDistribution, Distribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from .distributions import ChunkCorrelatedGaussian
from .lerobot_bridge import (
    check_n_action_steps,
    checkpoint_digest,
    rendering_settings,
    resolve_checkpoint,
    save_act_checkpoint,
)
from .networks import (
    ACTChunkActor,
    ACTEncoderCritic,
    ACTFlatDecoderCritic,
    ACTInputs,
    action_scale,
    check_act_fits,
    find_normalizers,
    load_act,
    renamed_chunk_size,
)

CRITICS = {"encoder": ACTEncoderCritic, "flat_decoder": ACTFlatDecoderCritic}
NOISE_SPACES = ("env", "normalized")


class RawObservation(BaseFeaturesExtractor):
    """Placeholder features extractor: ACT reads the raw observation dict itself (no CombinedExtractor/CNN)."""

    def __init__(self, observation_space: spaces.Space) -> None:
        super().__init__(observation_space, features_dim=1)

    def forward(self, observations: PyTorchObs) -> PyTorchObs:  # type: ignore[override]
        return observations


class ACTActorCriticPolicy(ActorCriticPolicy):
    """Actor = pretrained ACT without CVAE (first c actions = Gaussian mean); critic = encoder-value network.

    :param observation_space: Dict space with LeRobot keys (``observation.state``, ``observation.images.*``...).
    :param action_space: Box(c·d_a), as made by :class:`~pacact_sb3.ChunkStepWrapper`; c = its size / d_a.
    :param lr_schedule: the algorithm's learning-rate schedule (the actor's lr; paper 1e-6).
    :param pretrained_path: a LeRobot ACT checkpoint directory (config, weights, processors), or a
        ``lerobot-train`` output folder.
    :param act_config: instead of a checkpoint, an ``ACTConfig`` (random weights until a state dict is loaded:
        how a saved model is rebuilt).
    :param dataset_stats: normalisation stats for ``act_config`` (identity if None and no ``processors``).
    :param processors: ``(preprocessor, postprocessor)`` for ``act_config``: the checkpoint's own, as saved.
    :param pretrained_ref: ``{"path", "sha256", "visual_meshes"}`` of the checkpoint a saved model was built
        from (set automatically from ``pretrained_path``).
    :param log_std_init: initial log σ (paper: −5.5 Metal Touch, −3.0 Square), in ``noise_space`` units.
    :param noise_space: ``"env"`` (σ in env units, the paper's reading here) or ``"normalized"`` (σ in the
        checkpoint's normalised action units, scaled per dimension by the action std).
    :param critic: ``"encoder"`` (paper) or ``"flat_decoder"`` (ablation: keeps the decoder).
    :param keep_cvae: ablation: keep the CVAE, z ~ N(0, I) at every actor forward.
    :param critic_lr_scale: critic lr / actor lr (paper: 1e-5 / 1e-6 = 10); log σ uses the actor's lr.
    :param value_hidden: hidden widths of the value MLP (paper: 256, 256).
    :param n_action_steps: c, the actions executed per chunk (LeRobot's name); PACPPO passes the wrapper's. If
        None, c = action-space size / checkpoint d_a.
    :param noise_correlation: ρ, AR(1) correlation of each action dimension's noise along the chunk's c steps
        (:class:`~pacact_sb3.distributions.ChunkCorrelatedGaussian`; not in the paper). 0 (default): the paper's
        independent noise.
    :param chunk_size: deprecated, the old name of ``n_action_steps`` (zips saved before the rename carry it): a
        DeprecationWarning, then used as c.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        pretrained_path: str | os.PathLike | None = None,
        act_config: Any = None,
        dataset_stats: Mapping | None = None,
        log_std_init: float = -5.5,
        critic: str = "encoder",
        keep_cvae: bool = False,
        critic_lr_scale: float = 10.0,
        value_hidden: tuple[int, ...] = (256, 256),
        n_action_steps: int | None = None,
        noise_space: str = "env",
        noise_correlation: float = 0.0,
        processors: tuple | None = None,
        pretrained_ref: dict[str, Any] | None = None,
        chunk_size: int | None = None,
        **kwargs: Any,
    ) -> None:
        if (pretrained_path is None) == (act_config is None):
            raise ValueError("give exactly one of pretrained_path (a LeRobot ACT checkpoint dir) or act_config")
        if critic not in CRITICS:
            raise ValueError(f"critic must be one of {sorted(CRITICS)}, got {critic!r}")
        if noise_space not in NOISE_SPACES:
            raise ValueError(f"noise_space must be one of {NOISE_SPACES}, got {noise_space!r}")
        if kwargs.get("use_sde"):
            raise ValueError("ACTActorCriticPolicy uses a state-independent diagonal Gaussian, not use_sde")
        self.pretrained_path = None if pretrained_path is None else os.fspath(pretrained_path)
        self.act_config, self.dataset_stats, self.processors = act_config, dataset_stats, processors
        self.pretrained_ref = pretrained_ref
        self.critic_kind, self.keep_cvae = critic, keep_cvae
        self.critic_lr_scale, self.value_hidden = float(critic_lr_scale), tuple(value_hidden)
        self.n_action_steps = renamed_chunk_size(n_action_steps, chunk_size, type(self).__name__)
        self.noise_space, self.noise_correlation = noise_space, float(noise_correlation)
        kwargs.setdefault("features_extractor_class", RawObservation)
        kwargs.setdefault("normalize_images", False)
        kwargs["ortho_init"] = False  # never re-initialise pretrained weights
        super().__init__(observation_space, action_space, lr_schedule, log_std_init=log_std_init, **kwargs)

    # ----------------------------------------------------------------------------------------- building
    def _build(self, lr_schedule: Schedule) -> None:
        if self.pretrained_path is not None:
            folder = resolve_checkpoint(self.pretrained_path)
            self.pretrained_ref = {"path": str(folder.absolute()), "sha256": checkpoint_digest(folder),
                                   **rendering_settings(folder)}
            source = folder
        elif self.processors is not None:  # a saved model: its config and processors, weights from the zip
            from lerobot.policies.act.modeling_act import ACTPolicy

            source = (ACTPolicy(copy.deepcopy(self.act_config)), *self.processors)
        else:
            source = self.act_config
        policy, self.preprocessor, self.postprocessor = load_act(source, self.dataset_stats)
        config = policy.config
        self.lerobot_config = config
        step_dim = config.action_feature.shape[0]
        total = self.action_space.shape[0]
        c = self.n_action_steps
        if c is None and total % step_dim:
            raise ValueError(f"the checkpoint's action size is {step_dim} but the env's chunk action space "
                             f"has {total} dims (not a multiple); is the env's action size the same?")
        if c is not None and total != c * step_dim:
            raise ValueError(f"the checkpoint's action size is {step_dim} but the env's action size is "
                             f"{total / c:g} (chunk space of {total} dims for c={c})")
        check_act_fits(config, self.observation_space)
        norm, unnorm = find_normalizers(self.preprocessor, self.postprocessor)
        inputs = ACTInputs(config, norm)
        self.actor = ACTChunkActor(policy.model, config, inputs, unnorm, total // step_dim, self.keep_cvae)
        self.n_action_steps = self.actor.n_action_steps
        self.critic = CRITICS[self.critic_kind](policy.model, inputs, self.value_hidden)
        del policy  # the actor and the critic hold their own copies

        assert isinstance(self.action_dist, DiagGaussianDistribution), "ACT policies need a Box action space"
        # Eq. (4): a ~ N(μ_θ(s), Σ), Σ = diag(σ²): learnable, state-independent log σ (env units)
        self.step_action_dim = step_dim
        if self.noise_correlation:
            self.action_dist = ChunkCorrelatedGaussian(total, step_dim, self.noise_correlation)
        self.log_std = nn.Parameter(torch.full((total,), float(self.log_std_init)))
        # env units per normalised action unit, per chunk dim: σ_env = σ·scale with noise_space="normalized"
        self.register_buffer("action_scale", action_scale(unnorm, step_dim).repeat(self.n_action_steps),
                             persistent=False)
        noise_scale = self.action_scale if self.noise_space == "normalized" else torch.ones(total)
        self.register_buffer("log_noise_scale", noise_scale.log(), persistent=False)
        # value normalisation (PACPPO(normalize_values=True)): V(s) = critic(s)·value_std + value_mean
        self.register_buffer("value_mean", torch.zeros(()))
        self.register_buffer("value_std", torch.ones(()))
        actor_params = [p for p in self.actor.parameters() if p.requires_grad] + [self.log_std]
        critic_params = [p for p in self.critic.parameters() if p.requires_grad]
        lr = lr_schedule(1)
        if self.optimizer_class is torch.optim.Adam:  # the same update in one fused kernel: 3.7x faster on CPU
            self.optimizer_kwargs.setdefault("fused", True)
        self.optimizer = self.optimizer_class(
            [
                {"params": actor_params, "lr": lr, "lr_scale": 1.0, "name": "actor"},
                {"params": critic_params, "lr": lr * self.critic_lr_scale, "lr_scale": self.critic_lr_scale,
                 "name": "critic"},
            ],
            **self.optimizer_kwargs,
        )

    def standalone_kwargs(self, kwargs: Mapping[str, Any]) -> dict[str, Any]:
        """``kwargs`` (policy constructor arguments) with the checkpoint folder replaced by what was read from it:
        its config and processors, and ``pretrained_ref``; c under its name ``n_action_steps`` (a zip's old
        ``chunk_size`` is dropped). A model saved with them needs no folder to load."""
        kwargs = {k: v for k, v in kwargs.items() if k not in ("pretrained_path", "dataset_stats", "chunk_size")}
        return {**kwargs, "act_config": self.lerobot_config, "processors": (self.preprocessor, self.postprocessor),
                "pretrained_ref": self.pretrained_ref, "n_action_steps": self.n_action_steps}

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(critic=self.critic_kind, keep_cvae=self.keep_cvae, critic_lr_scale=self.critic_lr_scale,
                    value_hidden=self.value_hidden, noise_space=self.noise_space,
                    noise_correlation=self.noise_correlation)
        for key in ("net_arch", "activation_fn", "ortho_init"):
            data.pop(key, None)
        return self.standalone_kwargs(data)

    @property
    def rendering(self) -> dict[str, bool]:
        """How the pretraining frames were rendered (``{"visual_meshes": bool}``; the envs' default if unknown)."""
        return {"visual_meshes": bool((self.pretrained_ref or {}).get("visual_meshes", False))}

    # ------------------------------------------------------------------------------------------ forward
    def _distribution(self, mean: torch.Tensor) -> Distribution:
        return self.action_dist.proba_distribution(mean, self.log_std + self.log_noise_scale)

    def chunk_log_prob(self, distribution: Distribution, actions: torch.Tensor,
                       chunk_steps: torch.Tensor | None = None) -> torch.Tensor:
        """log π(a|s) over the flattened chunk; with ``chunk_steps`` (k per row) only over the first k·d_a
        dimensions, the actions that ran (a chunk cut short by the end of its episode)."""
        if chunk_steps is None:
            return distribution.log_prob(actions)  # Eq. (2): log π over the flattened c·d_a chunk
        if isinstance(distribution, ChunkCorrelatedGaussian):
            per_dim = distribution.log_prob_per_step_dim(actions)
        else:
            per_dim = distribution.distribution.log_prob(actions)
        executed = torch.arange(per_dim.shape[1], device=per_dim.device) < chunk_steps[:, None] * self.step_action_dim
        return (per_dim * executed).sum(dim=1)

    def forward(self, obs: PyTorchObs, deterministic: bool = False):
        return self.forward_with_distribution(obs, deterministic)[:3]

    def forward_with_distribution(self, obs: PyTorchObs, deterministic: bool = False):
        """SB3's ``forward`` (actions, V(s), log π(a|s)) and the distribution, whose mean μ_θ(s) PACPPO's
        rollout needs for the baseline penalty of Eq. (9)."""
        distribution = self._distribution(self.actor(obs))
        actions = distribution.get_actions(deterministic=deterministic)
        return actions, self.predict_values(obs), self.chunk_log_prob(distribution, actions), distribution

    def evaluate_actions(self, obs: PyTorchObs, actions: torch.Tensor, chunk_steps: torch.Tensor | None = None):
        """V(s), log π(a|s) (over the executed actions with ``chunk_steps``) and the entropy."""
        distribution = self._distribution(self.actor(obs))
        return (self.predict_values(obs), self.chunk_log_prob(distribution, actions, chunk_steps),
                distribution.entropy())

    def get_distribution(self, obs: PyTorchObs) -> Distribution:
        return self._distribution(self.actor(obs))

    def predict_values(self, obs: PyTorchObs) -> torch.Tensor:
        return self.critic(obs) * self.value_std + self.value_mean

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> torch.Tensor:
        return self.get_distribution(observation).get_actions(deterministic=deterministic)

    # ------------------------------------------------------------------------------------------- export
    def export_lerobot(self, out_dir: str | os.PathLike, overwrite: bool = False, n_action_steps: int | None = None):
        """Write the fine-tuned actor as a LeRobot ACT checkpoint (``use_vae`` off, no temporal ensembling, the
        checkpoint's processors) that ``ACTPolicy.from_pretrained`` loads.

        :param out_dir: checkpoint directory to create.
        :param overwrite: replace an existing directory.
        :param n_action_steps: actions LeRobot executes per predicted chunk before it replans; default c, the
            number the RL updates trained. Fewer replan more often from the same first actions of each chunk.
        :return: the directory.
        """
        import dataclasses
        import json

        from lerobot.policies.act.modeling_act import ACTPolicy
        from pacact_envs.recording import RENDERING_FILE

        n_action_steps = self.n_action_steps if n_action_steps is None else n_action_steps
        check_n_action_steps(n_action_steps, self.lerobot_config.chunk_size)
        config = dataclasses.replace(self.lerobot_config, use_vae=False, n_action_steps=n_action_steps,
                                     temporal_ensemble_coeff=None, pretrained_backbone_weights=None)
        policy = ACTPolicy(config)
        state = {k: v for k, v in self.actor.act.state_dict().items() if not k.startswith("vae_encoder")}
        policy.model.load_state_dict(state, strict=True)
        rendering = {} if self.pretrained_ref is None else {RENDERING_FILE: json.dumps(self.rendering)}
        return save_act_checkpoint(policy, self.preprocessor, self.postprocessor, out_dir, overwrite=overwrite,
                                   extra_files=rendering)
