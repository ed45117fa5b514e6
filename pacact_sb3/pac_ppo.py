"""PACPPO: chunk-level PPO with the hybrid KL constraint (paper: Hybrid KL-Regularized Policy Optimization,
Algorithm 1).

Differences from SB3's PPO, and nothing else:

* ``gamma`` is the paper's step-wise γ; GAE and time-out bootstrapping use Γ = γ^c with c
  (``n_action_steps``, LeRobot's name) read from the env's :class:`~pacact_sb3.ChunkStepWrapper`
  (``self.gamma`` holds Γ, ``self.step_gamma`` holds γ).
* ``train()`` adds β1·D̂_KL(π_old ‖ π_θ) to the loss. Estimator: Schulman's k3,
  KL ≈ E_{a~π_old}[(ρ − 1) − log ρ] with ρ = π_θ(a|s)/π_old(a|s) over the chunk's c·d_a dims (the
  rollout's log-probs are all it needs; unbiased, ≥ 0, differentiable, exactly 0 at θ = θ_old). The
  closed form for two diagonal Gaussians would need π_old's means, which SB3's buffer does not keep.
* The baseline penalty of Eq. (9) / Algorithm 1 (d = ‖μ_θ(s) − μ_base(s)‖², r = R_env − β2·d) is computed in
  the rollout (:meth:`PACPPO.collect_rollouts`, SB3's loop with the changes written in), batched across all envs,
  with the policy mean; nowhere else. The frozen baseline is rebuilt from the pretrained checkpoint on the first
  ``learn()``, never pickled: the zip keeps its path and a digest of its weights (``policy.pretrained_ref``),
  checked before it is used.
* Separate learning rates per optimizer group (actor ``learning_rate``, critic × ``critic_lr_scale``).
* Chunks cut short by the end of their episode (``cut_short="executed"``, the default): the log-prob, ratio and
  KL cover only the executed actions, and a time-limit bootstrap uses γ^k for a chunk of k < c steps — the
  meaning of the chunk-level MDP (``"full"``: every c·d_a dimension and Γ, as before).
* Options found by the convergence diagnosis (README, "Why post-training did not converge"; all off by
  default): the baseline penalty's d in the checkpoint's normalised action units (``penalty_space``),
  standardised value targets (``normalize_values``), separate gradient clipping of the critic
  (``critic_max_grad_norm``), and a critic warm-up (``critic_warmup_steps``: only the value loss is trained at
  first, so the advantages mean something before the pretrained actor moves).
* A saved zip stands alone (the checkpoint's config and processors travel in ``policy_kwargs``) and is
  written atomically (a temporary file, then renamed), so a kill during a save never leaves a broken zip.
* A log σ schedule (``log_std_final``, issue 11; off by default): log σ set, not learned, annealed linearly from
  the policy's ``log_std_init`` to ``log_std_final`` over the first ``log_std_anneal`` of training, so that late
  rollouts (and the objective PPO improves) are close to the deterministic policy that is evaluated.
* Logs: ``rollout/baseline_penalty``, ``rollout/env_reward``, ``rollout/force_*``, ``rollout/success_rate``
  (SB3), ``train/kl``, ``train/kl_penalty``, ``train/log_std`` + PPO's losses and clip fraction.
"""

from __future__ import annotations

import copy
import io
import os
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.distributions import Distribution
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import explained_variance, obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv
from torch.nn import functional as F

from .buffers import ChunkRolloutBuffer
from .lerobot_bridge import checkpoint_digest
from .metrics import force_safety_stats
from .networks import build_actor, frozen
from .policies import ACTActorCriticPolicy


def kl_k3(log_prob: th.Tensor, old_log_prob: th.Tensor) -> th.Tensor:
    """k3 estimate of KL(π_old ‖ π_θ) per sample, from log-probs of actions drawn from π_old."""
    log_ratio = log_prob - old_log_prob
    return th.exp(log_ratio) - 1.0 - log_ratio  # Eq. (8): D̂_KL(π_old‖π_θ), k3 estimator


class RolloutStats:
    """What :meth:`PACPPO.collect_rollouts` logs of one rollout: the baseline penalty (and its d in both units),
    the env reward, the cut-short chunks, the force statistics of the episodes and the baseline's time share.

    :param n_envs: number of envs.
    """

    def __init__(self, n_envs: int) -> None:
        self.penalties: list[np.ndarray] = []
        self.distances: list[tuple[np.ndarray, np.ndarray]] = []
        self.env_rewards: list[float] = []
        self.traces: list[list[float]] = [[] for _ in range(n_envs)]
        self.finished: list[np.ndarray] = []
        self.replays: list[tuple[bool, bool]] = []  # per ended episode under ReplayFailedStarts: replayed, success
        self.baseline_s = 0.0
        self.cut_short_count = 0
        self.start = time.perf_counter()

    def add(self, penalty: np.ndarray, infos: list[dict], dones: np.ndarray) -> None:
        """One chunk step of all envs."""
        self.penalties.append(penalty)
        for i, info in enumerate(infos):
            self.env_rewards.append(float(info.get("env_reward", np.nan)))
            self.traces[i].extend(info.get("forces", ()))
            if dones[i]:
                self.finished.append(np.asarray(self.traces[i]))
                self.traces[i] = []
                if "replayed_start" in info:
                    self.replays.append((bool(info["replayed_start"]), bool(info.get("is_success", False))))

    def record(self, logger) -> None:
        logger.record("rollout/cut_short_chunks", self.cut_short_count)
        if self.replays:  # ReplayFailedStarts: the share of episodes from a replayed start, and each kind's success
            replayed, success = np.array(self.replays).T
            logger.record("rollout/replayed_share", float(replayed.mean()))
            for name, kind in (("replayed", replayed), ("fresh", ~replayed)):
                if kind.any():
                    logger.record(f"rollout/{name}_start_success", float(success[kind].mean()))
        if self.distances:  # d = ‖μ_θ − μ_base‖² per chunk, both units, whichever the penalty uses
            logger.record("rollout/baseline_d_env", float(np.mean([d for d, _ in self.distances])))
            logger.record("rollout/baseline_d_normalized", float(np.mean([d for _, d in self.distances])))
        logger.record("rollout/baseline_penalty", float(np.mean(self.penalties)))
        logger.record("rollout/env_reward", float(np.nanmean(self.env_rewards)))
        total = time.perf_counter() - self.start
        logger.record("rollout/baseline_time_share", self.baseline_s / max(total, 1e-9))
        traces = self.finished + [np.asarray(t) for t in self.traces if t]
        if traces:
            for key, value in force_safety_stats(traces, horizon=None).items():
                logger.record(f"rollout/force_{key}", value)


class PACPPO(PPO):
    """Chunk-level PPO for ACT policies (paper defaults).

    :param policy: ``"ACTPolicy"`` or :class:`~pacact_sb3.ACTActorCriticPolicy` (with ``policy_kwargs=
        dict(pretrained_path=CKPT_DIR)``).
    :param env: envs wrapped in :class:`~pacact_sb3.ChunkStepWrapper` (paper: 16 of them).
    :param learning_rate: actor lr (paper 1e-6); the critic's is this × ``policy_kwargs["critic_lr_scale"]``.
    :param n_steps: chunk steps per env per rollout.
    :param batch_size: minibatch size (paper 32).
    :param n_epochs: PPO epochs (paper 8).
    :param gamma: the step-wise discount γ (paper 0.99); GAE uses Γ = γ^c.
    :param beta1: β1, weight of the KL(π_old ‖ π_θ) loss term (paper 3.0).
    :param beta2: β2, weight of the baseline penalty of Eq. (9) (paper 2.0); 0: no penalty, no baseline.
    :param critic_warmup_steps: chunk steps (summed over envs) during which the actor and log σ stay frozen
        and only the critic is trained (0, the paper: none).
    :param cut_short: ``"executed"`` (a chunk cut short by its episode's end is scored over its executed actions,
        and bootstrapped with γ^k) or ``"full"`` (all c·d_a dimensions and Γ).
    :param penalty_space: units of the baseline penalty's d: ``"env"`` (the paper's reading here: rad²) or
        ``"normalized"`` (the checkpoint's normalised action units, per dimension divided by the action std).
    :param normalize_values: fit the critic to standardised returns (running mean / std, with the value
        head rescaled to keep its outputs when the statistics move: PopArt's "preserving outputs").
    :param critic_max_grad_norm: clip the critic's gradient norm separately by this (``max_grad_norm`` then
        covers the actor and log σ only); None: one norm over all parameters (SB3's).
    :param baseline_path: where the pretrained checkpoint is now, if it moved since the model was made (e.g.
        ``PACPPO.load(zip, env, baseline_path=DIR)``); its digest must match the one the model recorded.
    :param log_std_final: anneal log σ (in the policy's ``noise_space`` units) linearly from the policy's
        ``log_std_init`` to this over the first ``log_std_anneal`` share of ``learn()``'s chunk steps, then hold it;
        log σ is then set before each rollout and excluded from the gradient. None (the paper): log σ is learned.
    :param log_std_anneal: share of training (0, 1] over which ``log_std_final`` is reached.
    :param kwargs: everything else :class:`stable_baselines3.PPO` takes.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {**PPO.policy_aliases, "ACTPolicy": ACTActorCriticPolicy}

    def __init__(
        self,
        policy: str | type[ACTActorCriticPolicy],
        env: GymEnv | str | None,
        learning_rate: float | Schedule = 1e-6,
        n_steps: int = 64,
        batch_size: int = 32,
        n_epochs: int = 8,
        gamma: float = 0.99,
        gae_lambda: float = 0.95,
        clip_range: float | Schedule = 0.2,
        ent_coef: float = 0.001,
        beta1: float = 3.0,
        beta2: float = 2.0,
        critic_warmup_steps: int = 0,
        cut_short: str = "executed",
        penalty_space: str = "env",
        normalize_values: bool = False,
        critic_max_grad_norm: float | None = None,
        baseline_path: str | os.PathLike | None = None,
        log_std_final: float | None = None,
        log_std_anneal: float = 1.0,
        **kwargs: Any,
    ) -> None:
        if cut_short not in ("executed", "full"):
            raise ValueError(f"cut_short must be 'executed' or 'full', got {cut_short!r}")
        if penalty_space not in ("env", "normalized"):
            raise ValueError(f"penalty_space must be 'env' or 'normalized', got {penalty_space!r}")
        if not 0.0 < log_std_anneal <= 1.0:
            raise ValueError(f"log_std_anneal must be in (0, 1], got {log_std_anneal!r}")
        self.log_std_final = None if log_std_final is None else float(log_std_final)
        self.log_std_anneal = float(log_std_anneal)
        self.step_gamma, self.beta1, self.beta2 = gamma, beta1, beta2
        self.critic_warmup_steps = int(critic_warmup_steps)
        self.cut_short, self.penalty_space = cut_short, penalty_space
        self.normalize_values, self.critic_max_grad_norm = bool(normalize_values), critic_max_grad_norm
        self.return_rms = RunningMeanStd(shape=())
        kwargs.setdefault("rollout_buffer_class", ChunkRolloutBuffer)
        self.baseline_actor, self.baseline_path = None, baseline_path
        super().__init__(policy, env, learning_rate=learning_rate, n_steps=n_steps, batch_size=batch_size,
                         n_epochs=n_epochs, gamma=gamma, gae_lambda=gae_lambda, clip_range=clip_range,
                         ent_coef=ent_coef, **kwargs)

    # ------------------------------------------------------------------------------------------- setup
    def _setup_model(self) -> None:
        # a zip saved before LeRobot's names holds c as "chunk_size" (and the removed "batched_baseline")
        legacy_c = self.__dict__.pop("chunk_size", None)
        self.__dict__.pop("batched_baseline", None)
        if self.env is not None:
            try:
                sizes = set(self.env.get_attr("n_action_steps"))
            except AttributeError as err:
                raise ValueError("PACPPO needs envs wrapped in pacact_sb3.ChunkStepWrapper") from err
            if len(sizes) != 1:
                raise ValueError(f"all envs must execute one chunk length n_action_steps, got {sorted(sizes)}")
            self.n_action_steps = sizes.pop()
        elif legacy_c is not None:
            self.n_action_steps = legacy_c
        self.gamma = self.step_gamma**self.n_action_steps  # Eq. (3): chunk-level GAE with Γ = γ^c
        self.policy_kwargs = {"n_action_steps": self.n_action_steps, **self.policy_kwargs}  # c from the wrapper
        super()._setup_model()
        if isinstance(self.policy, ACTActorCriticPolicy):  # what save() pickles: config + processors, no folder
            self.policy_kwargs = self.policy.standalone_kwargs(self.policy_kwargs)
        if self.log_std_final is not None:
            self.policy.log_std.requires_grad_(False)  # scheduled, not learned (Adam skips it: no gradient)

    def scheduled_log_std(self) -> float:
        """log σ of the ``log_std_final`` schedule at the current chunk step of ``learn()``."""
        start = float(self.policy.log_std_init)
        done = self.num_timesteps / max(self._total_timesteps * self.log_std_anneal, 1e-9)
        return start + (self.log_std_final - start) * min(max(done, 0.0), 1.0)

    # ------------------------------------------------------------------------------------------ rollout
    def collect_rollouts(self, env: VecEnv, callback: BaseCallback, rollout_buffer: ChunkRolloutBuffer,
                         n_rollout_steps: int) -> bool:
        """SB3's ``OnPolicyAlgorithm.collect_rollouts`` (2.9.2) with PAC-ACT's changes written in, as sb3-contrib's
        ``MaskablePPO`` writes in its action masks. After each chunk step:

        * the baseline penalty of Eq. (9) is subtracted from the reward (:meth:`baseline_penalty`, with the policy
          mean, all envs in one batch) and stored in ``info["baseline_penalty"]``;
        * the buffer gets the chunk's executed-step count; with ``cut_short="executed"`` a chunk cut short by the
          end of its episode is scored over its executed actions only, and a time-limit bootstrap of a chunk of
          k steps uses γ^k (SB3: Γ = γ^c for every chunk).

        Before the rollout the ``log_std_final`` schedule sets log σ; after it, :class:`RolloutStats` are logged.
        SB3's ``use_sde``, squashing and discrete branches are left out: the ACT policy has none of them.
        """
        assert self._last_obs is not None, "No previous observation was provided"
        if self.log_std_final is not None:  # set before the rollout: train() scores it with the same σ
            with th.no_grad():
                self.policy.log_std.fill_(self.scheduled_log_std())
        self.policy.set_training_mode(False)
        n_steps = 0
        rollout_buffer.reset()
        stats = RolloutStats(env.num_envs)
        callback.on_rollout_start()

        while n_steps < n_rollout_steps:
            with th.no_grad():
                obs_tensor = obs_as_tensor(self._last_obs, self.device)
                actions, values, log_probs, distribution = self.policy.forward_with_distribution(obs_tensor)
            actions = actions.cpu().numpy()
            clipped_actions = np.clip(actions, self.action_space.low, self.action_space.high)
            new_obs, rewards, dones, infos = env.step(clipped_actions)
            self.num_timesteps += env.num_envs

            chunk_steps = np.array([info["chunk_steps"] for info in infos])
            if self.cut_short == "executed":
                stats.cut_short_count += self._cut_short_chunks(distribution, actions, chunk_steps, log_probs,
                                                                rewards, infos, dones)
            penalty = np.zeros(env.num_envs)
            if self.beta2 > 0:
                t0 = time.perf_counter()
                penalty, d_env, d_normalized = self.baseline_penalty(obs_tensor, distribution.distribution.mean)
                stats.baseline_s += time.perf_counter() - t0
                stats.distances.append((d_env, d_normalized))
                rewards -= penalty.astype(rewards.dtype)  # Eq. (9) (r'_t): r = R_env − β2·d
            for info, p in zip(infos, penalty, strict=True):
                info["baseline_penalty"] = float(p)
            stats.add(penalty, infos, dones)

            callback.update_locals(locals())
            if not callback.on_step():
                return False
            self._update_info_buffer(infos, dones)
            n_steps += 1

            # time-out bootstrap with the value function (SB3's), Γ·V(s_T)
            for idx, done in enumerate(dones):
                terminal_obs = infos[idx].get("terminal_observation")
                if done and terminal_obs is not None and infos[idx].get("TimeLimit.truncated", False):
                    with th.no_grad():
                        terminal_value = self.policy.predict_values(self.policy.obs_to_tensor(terminal_obs)[0])[0]
                    rewards[idx] += self.gamma * terminal_value

            rollout_buffer.chunk_steps[rollout_buffer.pos] = chunk_steps  # the transition added next, at pos
            rollout_buffer.add(self._last_obs, actions, rewards, self._last_episode_starts, values, log_probs)
            self._last_obs = new_obs
            self._last_episode_starts = dones

        with th.no_grad():
            values = self.policy.predict_values(obs_as_tensor(new_obs, self.device))
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)
        stats.record(self.logger)
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

    def _cut_short_chunks(self, distribution: Distribution, actions: np.ndarray, chunk_steps: np.ndarray,
                          log_probs: th.Tensor, rewards: np.ndarray, infos: list[dict], dones: np.ndarray) -> int:
        """``cut_short="executed"``: re-score each chunk cut short by the end of its episode (k < c actions ran)
        over its executed actions, in ``log_probs``, and correct its time-limit bootstrap from SB3's Γ·V(s_T)
        (added after this) to γ^k·V(s_T), in ``rewards``. Returns how many chunks were cut short."""
        short = np.flatnonzero(chunk_steps < self.n_action_steps)
        if len(short) == 0:
            return 0
        policy = self.policy
        with th.no_grad():
            executed = policy.chunk_log_prob(distribution, th.as_tensor(actions, device=self.device),
                                             th.as_tensor(chunk_steps, device=self.device))
            log_probs[short] = executed[short]
            for idx in short:
                terminal_obs = infos[idx].get("terminal_observation")
                if dones[idx] and infos[idx].get("TimeLimit.truncated", False) and terminal_obs is not None:
                    value = policy.predict_values(policy.obs_to_tensor(terminal_obs)[0])[0].item()
                    rewards[idx] += (self.step_gamma ** chunk_steps[idx] - self.gamma) * value  # Γ → γ^k
        return len(short)

    def baseline_penalty(self, obs: dict[str, th.Tensor], mean: th.Tensor) -> tuple[np.ndarray, ...]:
        """β2·d per env, with d = ‖μ_θ(s) − μ_base(s)‖² (Algorithm 1: the policy mean against the frozen baseline).

        :param obs: the batch of observations the chunks were chosen at.
        :param mean: μ_θ(s) of that batch, (n_envs, c·d_a), env units.
        :return: the penalty β2·d, and d in env units and in the checkpoint's normalised action units (the
            penalty uses the units of ``penalty_space``).
        """
        with th.no_grad():
            diff = mean - self.baseline_actor(obs)
            d_env = diff.pow(2).sum(dim=1).cpu().numpy()
            d_normalized = (diff / self.policy.action_scale).pow(2).sum(dim=1).cpu().numpy()
        d = d_normalized if self.penalty_space == "normalized" else d_env
        return self.beta2 * d, d_env, d_normalized  # Eq. (9) (r'_t): the penalty β2·d of r' = r − β2·d

    def _setup_learn(self, total_timesteps: int, callback: MaybeCallback = None, *args: Any, **kwargs: Any):
        if self.beta2 > 0 and self.baseline_actor is None:
            self.baseline_actor = self._make_baseline()
        return super()._setup_learn(total_timesteps, callback, *args, **kwargs)

    def _make_baseline(self):
        """Frozen μ_base: rebuilt from the pretrained checkpoint (its digest checked); a policy built from a bare
        config uses a copy of its actor now."""
        ref = getattr(self.policy, "pretrained_ref", None)
        if ref is not None:
            path = Path(self.baseline_path or ref["path"])
            if not (path / "config.json").is_file():
                raise FileNotFoundError(
                    f"training needs the pretrained checkpoint {path} (the frozen baseline of Eq. (9)) and it is not "
                    "there; restore it, or pass its new location: PACPPO.load(zip, env, baseline_path=DIR)")
            if checkpoint_digest(path) != ref["sha256"]:
                raise ValueError(f"{path} is not the checkpoint this model was post-trained from (weights digest "
                                 f"{checkpoint_digest(path)[:12]}… != {ref['sha256'][:12]}…)")
            return frozen(build_actor(path, self.n_action_steps)[0].to(self.device))
        if self.num_timesteps > 0:
            warnings.warn("policy built from act_config (no checkpoint path): the baseline is a copy of the "
                          "current actor, not of the pretrained one", stacklevel=3)
        return frozen(copy.deepcopy(self.policy.actor))

    def _update_value_normalization(self) -> None:
        """Running mean / std of the rollout's returns; the value head's last layer is rescaled so V(s) is
        unchanged by the update (PopArt's "preserving outputs")."""
        self.return_rms.update(self.rollout_buffer.returns.flatten())
        policy = self.policy
        old_mean, old_std = policy.value_mean.clone(), policy.value_std.clone()
        new_mean = th.as_tensor(self.return_rms.mean, dtype=th.float32, device=self.device)
        new_std = th.as_tensor(np.sqrt(self.return_rms.var), dtype=th.float32, device=self.device).clamp(min=1e-2)
        head = policy.critic.value_head[-1]
        with th.no_grad():
            head.weight.mul_(old_std / new_std)
            head.bias.mul_(old_std).add_(old_mean - new_mean).div_(new_std)
            policy.value_mean.copy_(new_mean)
            policy.value_std.copy_(new_std)

    def _clip_gradients(self) -> None:
        """One norm over all parameters (SB3's), or the actor's and the critic's clipped separately."""
        if self.critic_max_grad_norm is None:
            th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            return
        groups = {group["name"]: group["params"] for group in self.policy.optimizer.param_groups}
        th.nn.utils.clip_grad_norm_(groups["actor"], self.max_grad_norm)
        th.nn.utils.clip_grad_norm_(groups["critic"], self.critic_max_grad_norm)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "baseline_actor"]

    def save(self, path: str | os.PathLike | io.BufferedIOBase, *args: Any, **kwargs: Any) -> None:
        """SB3's save, written to a temporary file beside ``path`` and renamed over it: atomic."""
        if isinstance(path, io.BufferedIOBase):
            return super().save(path, *args, **kwargs)
        path = Path(path)
        path = path if path.suffix else path.with_suffix(".zip")  # SB3's own rule
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(handle)
        try:
            with open(tmp, "wb") as file:
                super().save(file, *args, **kwargs)
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)

    def _update_learning_rate(self, optimizers: list[th.optim.Optimizer] | th.optim.Optimizer) -> None:
        lr = self.lr_schedule(self._current_progress_remaining)
        self.logger.record("train/learning_rate", lr)
        for optimizer in optimizers if isinstance(optimizers, list) else [optimizers]:
            for group in optimizer.param_groups:
                group["lr"] = lr * group.get("lr_scale", 1.0)  # paper: actor 1e-6, critic 1e-5

    def learn(self, total_timesteps: int, callback: MaybeCallback = None, log_interval: int = 1,
              tb_log_name: str = "PACPPO", reset_num_timesteps: bool = True, progress_bar: bool = False) -> PACPPO:
        """PPO's ``learn``, its tensorboard runs named ``PACPPO_N`` (as ``pacact train`` names them)."""
        return super().learn(total_timesteps, callback=callback, log_interval=log_interval, tb_log_name=tb_log_name,
                             reset_num_timesteps=reset_num_timesteps, progress_bar=progress_bar)

    def export_lerobot(self, out_dir: str, overwrite: bool = False, n_action_steps: int | None = None):
        """Write the fine-tuned actor as a LeRobot ACT checkpoint (see ``ACTActorCriticPolicy.export_lerobot``)."""
        return self.policy.export_lerobot(out_dir, overwrite=overwrite, n_action_steps=n_action_steps)

    # ------------------------------------------------------------------------------------------- train
    def train(self) -> None:
        """PPO update (SB3's, unchanged) with the β1·KL(π_old ‖ π_θ) term added to the loss."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)  # type: ignore[operator]
        if self.clip_range_vf is not None:
            clip_range_vf = self.clip_range_vf(self._current_progress_remaining)  # type: ignore[operator]

        if self.normalize_values:
            self._update_value_normalization()
        warmup = self.num_timesteps <= self.critic_warmup_steps  # critic warm-up: the actor does not move yet
        entropy_losses, pg_losses, value_losses, clip_fractions, kls = [], [], [], [], []
        continue_training = True
        for epoch in range(self.n_epochs):
            approx_kl_divs = []
            for rollout_data in self.rollout_buffer.get(self.batch_size):
                actions = rollout_data.actions
                if isinstance(self.action_space, spaces.Discrete):
                    actions = rollout_data.actions.long().flatten()
                chunk_steps = rollout_data.chunk_steps if self.cut_short == "executed" else None
                values, log_prob, entropy = self.policy.evaluate_actions(rollout_data.observations, actions,
                                                                         chunk_steps)
                values = values.flatten()
                advantages = rollout_data.advantages
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)

                ratio = th.exp(log_prob - rollout_data.old_log_prob)  # Eq. (2): chunk-level ratio ρ_τ
                # Eq. (6): L_PPO, clipped surrogate
                policy_loss_1 = advantages * ratio
                policy_loss_2 = advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)
                policy_loss = -th.min(policy_loss_1, policy_loss_2).mean()
                pg_losses.append(policy_loss.item())
                clip_fractions.append(th.mean((th.abs(ratio - 1) > clip_range).float()).item())

                if self.clip_range_vf is None:
                    values_pred = values
                else:
                    values_pred = rollout_data.old_values + th.clamp(
                        values - rollout_data.old_values, -clip_range_vf, clip_range_vf
                    )
                value_loss = F.mse_loss(rollout_data.returns, values_pred)  # Algorithm 1: L_value = MSE(V, V_target)
                if self.normalize_values:
                    value_loss = value_loss / self.policy.value_std**2  # the MSE of the standardised targets
                value_losses.append(value_loss.item())
                entropy_loss = -th.mean(-log_prob) if entropy is None else -th.mean(entropy)
                entropy_losses.append(entropy_loss.item())

                kl = kl_k3(log_prob, rollout_data.old_log_prob).mean()  # D̂_KL(π_old‖π_θ), differentiable
                kls.append(kl.item())
                # Eq. (8) / Algorithm 1: L_train: −L_PPO + β1·D̂_KL + c_v·L_value − c_e·H
                loss = policy_loss + self.beta1 * kl + self.vf_coef * value_loss + self.ent_coef * entropy_loss
                if warmup:
                    loss = self.vf_coef * value_loss  # no gradient reaches the actor or log σ

                approx_kl_div = kl.detach().cpu().numpy()  # same k3 quantity SB3 uses for target_kl
                approx_kl_divs.append(approx_kl_div)
                if self.target_kl is not None and approx_kl_div > 1.5 * self.target_kl:
                    continue_training = False
                    if self.verbose >= 1:
                        print(f"Early stopping at step {epoch} due to reaching max kl: {approx_kl_div:.2f}")
                    break

                self.policy.optimizer.zero_grad()
                loss.backward()
                self._clip_gradients()
                self.policy.optimizer.step()

            self._n_updates += 1
            if not continue_training:
                break

        explained_var = explained_variance(self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten())
        self.logger.record("train/entropy_loss", np.mean(entropy_losses))
        self.logger.record("train/policy_gradient_loss", np.mean(pg_losses))
        self.logger.record("train/value_loss", np.mean(value_losses))
        self.logger.record("train/approx_kl", np.mean(approx_kl_divs))
        self.logger.record("train/kl", np.mean(kls))
        self.logger.record("train/kl_penalty", self.beta1 * np.mean(kls))
        self.logger.record("train/clip_fraction", np.mean(clip_fractions))
        self.logger.record("train/loss", loss.item())
        self.logger.record("train/explained_variance", explained_var)
        self.logger.record("train/critic_warmup", float(warmup))
        if self.normalize_values:
            self.logger.record("train/value_mean", self.policy.value_mean.item())
            self.logger.record("train/value_std", self.policy.value_std.item())
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())
            self.logger.record("train/log_std", self.policy.log_std.mean().item())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)
        if self.clip_range_vf is not None:
            self.logger.record("train/clip_range_vf", clip_range_vf)
