"""Policy runners for :func:`pacact_sb3.evaluation.rollout.evaluate`."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from ..deploy import DeployedActor, OnnxRunner
from ..lerobot_bridge import (
    act_read_features,
    check_features_fit_env,
    checkpoint_env_kwargs,
    load_act_checkpoint,
    model_env_kwargs,
    observation_to_batch,
    resolve_checkpoint,
)
from ..pac_ppo import PACPPO


class LeRobotACTRunner:
    """Runs a LeRobot ACT checkpoint exactly as it was trained: its processors, its chunking or temporal
    ensembling (``policy.select_action``), deterministic (the CVAE is not sampled at inference).

    :param path: a LeRobot checkpoint directory (``config.json``, ``model.safetensors``, processor files), or a
        ``lerobot-train`` output folder (:func:`~pacact_sb3.lerobot_bridge.resolve_checkpoint`).
    :param name: label in reports (default: the name of the folder given).
    """

    def __init__(self, path: str | Path, name: str | None = None, device: str = "cpu") -> None:
        self.path = resolve_checkpoint(path)
        self.policy, self.preprocessor, self.postprocessor = load_act_checkpoint(self.path, device=device)
        self.name = name or Path(path).name
        self.device = device
        self._steps = 0

    def env_kwargs(self) -> dict:
        return checkpoint_env_kwargs(self.policy.config.input_features, self.path)

    def features(self) -> tuple[dict, dict]:
        """``(inputs ACT reads, outputs)`` of the policy, LeRobot ``PolicyFeature`` s by key."""
        return act_read_features(self.policy.config), dict(self.policy.config.output_features)

    def check_env(self, env: gym.Env) -> None:
        check_features_fit_env(*self.features(), env)

    def reset(self) -> None:
        self.policy.reset()
        self._steps = 0

    def act(self, observation: dict[str, np.ndarray]) -> tuple[np.ndarray, bool]:
        # select_action plans a chunk every n_action_steps calls from reset() (every call with temporal ensembling)
        config = self.policy.config
        ensembling = getattr(config, "temporal_ensemble_coeff", None) is not None
        decided = ensembling or self._steps % config.n_action_steps == 0
        self._steps += 1
        with torch.inference_mode():
            batch = self.preprocessor(observation_to_batch(observation, device=self.device))
            action = self.postprocessor(self.policy.select_action(batch))
        return action.squeeze(0).cpu().numpy().astype(np.float32), decided


class LeRobotDiffusionRunner(LeRobotACTRunner):
    """Runs a LeRobot ``DiffusionPolicy`` checkpoint like :class:`LeRobotACTRunner`: its processors, its own
    observation history and action queue (``select_action``); a decision is a call that denoised a new chunk.
    Needs LeRobot's ``diffusion`` extra (``diffusers``)."""

    def __init__(self, path: str | Path, name: str | None = None, device: str = "cpu") -> None:
        from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy
        from lerobot.policies.factory import make_pre_post_processors

        self.path = resolve_checkpoint(path)
        self.policy = DiffusionPolicy.from_pretrained(self.path, local_files_only=True).to(device).eval()
        self.preprocessor, self.postprocessor = make_pre_post_processors(
            self.policy.config, pretrained_path=str(self.path),
            preprocessor_overrides={"device_processor": {"device": device}})
        self.name = name or Path(path).name
        self.device = device
        self._steps = 0


class SB3Runner:
    """Runs a PACPPO (or plain PPO-loaded) chunk model: one forward per c control steps, the predicted c·d_a
    chunk queued and executed action by action. Deterministic by default (the policy mean, the paper's protocol).

    :param model: a loaded SB3 model with an :class:`~pacact_sb3.ACTActorCriticPolicy`, or the path of its zip.
    :param name: label in reports (default: the zip's stem, or ``"pacppo"``; `` (sampled)`` added if stochastic).
    :param stochastic: sample each chunk from π_θ(·|s) at the policy's learnt σ instead (not the paper's
        protocol; README, "Why post-training did not converge": on Contour the sampled policy succeeds more often
        than its mean).
    :param seed: seed of the sampling noise (one stream over the runner's episodes).
    :param bf16: run the mean through :class:`~pacact_sb3.deploy.DeployedActor` in bfloat16 autocast (faster on
        CPUs with BF16 matrix units, not exact; `` (bf16)`` added to the name). Deterministic chunks only.
    """

    def __init__(self, model, name: str | None = None, device: str = "cpu", stochastic: bool = False,
                 seed: int = 0, bf16: bool = False) -> None:
        if stochastic and bf16:
            raise ValueError("bf16 runs the deployed mean; sampled chunks are float32 only")
        if isinstance(model, str | Path):
            name = name or Path(model).stem
            model = PACPPO.load(model, device=device)
        self.model = model
        self.name = (name or "pacppo") + (" (sampled)" if stochastic else "") + (" (bf16)" if bf16 else "")
        self.n_action_steps = int(model.policy.n_action_steps)
        self.stochastic, self._noise = stochastic, torch.Generator().manual_seed(seed)
        self._bf16_actor = DeployedActor(model.policy.actor, bf16=True).eval() if bf16 else None
        self._queue: list[np.ndarray] = []

    def env_kwargs(self) -> dict:
        return model_env_kwargs(self.model.policy)

    def features(self) -> tuple[dict, dict]:
        """``(inputs ACT reads, outputs)`` of the policy's ACT, LeRobot ``PolicyFeature`` s by key."""
        config = self.model.policy.lerobot_config
        return act_read_features(config), dict(config.output_features)

    def check_env(self, env: gym.Env) -> None:
        check_features_fit_env(*self.features(), env)

    def reset(self) -> None:
        self._queue = []

    def act(self, observation: dict[str, np.ndarray]) -> tuple[np.ndarray, bool]:
        decided = not self._queue
        if decided:  # the deterministic actor μ_θ(s) alone, as deployed (what model.predict returns, less its overhead)
            obs = {k: torch.as_tensor(v) for k, v in observation.items()}
            with torch.inference_mode():
                if self._bf16_actor is not None:
                    chunk = self._bf16_actor(*(obs[key][None] for key in self._bf16_actor.keys))
                else:
                    chunk = self.model.policy.actor(obs)
                if self.stochastic:  # a ~ N(μ_θ(s), Σ) around that mean, the same distribution as in training
                    with torch.random.fork_rng(devices=[]):
                        torch.manual_seed(int(torch.randint(2**62, (), generator=self._noise)))
                        chunk = self.model.policy._distribution(chunk).sample()
            space = self.model.action_space  # clipped to the chunk space, as SB3's predict does
            chunk = np.clip(chunk.cpu().numpy()[0], space.low, space.high).astype(np.float32)
            self._queue = list(chunk.reshape(self.n_action_steps, -1))
        return self._queue.pop(0), decided


def load_runner(path: str | Path, device: str = "cpu", name: str | None = None,
                stochastic: bool = False, bf16: bool = False) -> LeRobotACTRunner | SB3Runner:
    """A runner for a LeRobot ACT or Diffusion Policy checkpoint folder (or ``lerobot-train`` output), a PAC-ACT
    (SB3) ``.zip`` or an exported ``.onnx`` actor; ``stochastic`` (zips only: they hold a learnt σ) samples chunks,
    ``bf16`` (zips only) runs the deployed mean in bfloat16."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no policy at {path}")
    if stochastic and path.suffix != ".zip":
        raise ValueError(f"{path}: sampled chunks need a PAC-ACT .zip (its learnt σ); evaluate it without --stochastic")
    if bf16 and path.suffix != ".zip":
        raise ValueError(f"{path}: bf16 runs a PAC-ACT .zip's actor; evaluate it without --bf16")
    if path.is_dir():
        kind = json.loads((resolve_checkpoint(path) / "config.json").read_text()).get("type")
        runner = LeRobotDiffusionRunner if kind == "diffusion" else LeRobotACTRunner
        return runner(path, name=name, device=device)
    if path.suffix == ".zip":
        return SB3Runner(path, name=name, device=device, stochastic=stochastic, bf16=bf16)
    if path.suffix == ".onnx":
        return OnnxRunner(path, name=name)
    raise ValueError(f"{path} is neither a LeRobot checkpoint folder (config.json), a PAC-ACT .zip nor an .onnx actor")
