"""Exploration noise correlated along the chunk's time axis (issue 11; not in the paper, off by default).

The paper's π_θ(a|s) = N(μ_θ(s), diag(σ²)) draws the c·d_a noises of a chunk independently. Metal Touch's
actions are absolute joint targets tracked by a PD controller, which low-pass filters them: c independent
noises mostly cancel, and the arm's displacement within a chunk is about σ/√c. ``ChunkCorrelatedGaussian``
keeps every per-step marginal N(μ, σ²) but makes each action dimension's c noises an AR(1) sequence,
corr(ε_t, ε_s) = ρ^|t−s|, so a chunk explores a displaced trajectory instead of jitter.

Σ = diag(σ) (L Lᵀ ⊗ I_da) diag(σ) with L the Cholesky factor of the c×c AR(1) correlation. L is lower
triangular, so the first k executed steps of a chunk have the marginal density of the first k rows: masking
the per-step log-densities to those steps (``cut_short="executed"``) stays exact.
"""

from __future__ import annotations

import math

import torch
from stable_baselines3.common.distributions import DiagGaussianDistribution

LOG_SQRT_2PI = 0.5 * math.log(2 * math.pi)


def ar1_cholesky(steps: int, correlation: float) -> torch.Tensor:
    """Lower Cholesky factor of the steps×steps AR(1) correlation matrix R_ts = ρ^|t−s|."""
    t = torch.arange(steps, dtype=torch.float64)
    return torch.linalg.cholesky(correlation ** (t[:, None] - t[None, :]).abs()).float()


class ChunkCorrelatedGaussian(DiagGaussianDistribution):
    """N(μ, Σ) over a flattened (time-major) c×d_a chunk, per-step std σ, AR(1) correlation ρ along time.

    :param action_dim: c·d_a, the flattened chunk size.
    :param step_dim: d_a, the action size of one control step.
    :param correlation: ρ in [0, 1); 0 gives the diagonal Gaussian's densities.
    """

    def __init__(self, action_dim: int, step_dim: int, correlation: float) -> None:
        super().__init__(action_dim)
        if not 0.0 <= correlation < 1.0:
            raise ValueError(f"noise_correlation must be in [0, 1), got {correlation!r}")
        if action_dim % step_dim:
            raise ValueError(f"chunk size {action_dim} is not a multiple of the step action size {step_dim}")
        self.step_dim, self.correlation = step_dim, correlation
        self.chol = ar1_cholesky(action_dim // step_dim, correlation)
        self.log_diag = self.chol.diagonal().log()  # log det L = Σ_t log L_tt, one term per time step

    def proba_distribution(self, mean_actions: torch.Tensor, log_std: torch.Tensor) -> ChunkCorrelatedGaussian:
        super().proba_distribution(mean_actions, log_std)  # self.distribution: the per-step marginals
        self.chol, self.log_diag = self.chol.to(mean_actions), self.log_diag.to(mean_actions)
        return self

    def _by_step(self, x: torch.Tensor) -> torch.Tensor:
        return x.reshape(*x.shape[:-1], -1, self.step_dim)  # (..., c, d_a)

    def log_prob_per_step_dim(self, actions: torch.Tensor) -> torch.Tensor:
        """Per-(t, i) terms of log π(a|s), flattened like the chunk; their sum over any leading set of steps is
        the log-density of those steps' actions."""
        mean, std = self.distribution.mean, self.distribution.stddev
        scaled = self._by_step((actions - mean) / std)
        white = torch.linalg.solve_triangular(self.chol, scaled, upper=False)  # z = L⁻¹ (a − μ)/σ ~ N(0, I)
        terms = -0.5 * white**2 - LOG_SQRT_2PI - self.log_diag[:, None]
        return terms.flatten(-2) - std.log()

    def log_prob(self, actions: torch.Tensor) -> torch.Tensor:
        return self.log_prob_per_step_dim(actions).sum(dim=-1)

    def entropy(self) -> torch.Tensor:
        return super().entropy() + self.step_dim * self.log_diag.sum()

    def sample(self) -> torch.Tensor:
        std = self.distribution.stddev
        noise = self.chol @ self._by_step(torch.randn_like(std))  # AR(1) along each dimension's c steps
        return self.distribution.mean + std * noise.flatten(-2)
