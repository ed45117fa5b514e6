#!/usr/bin/env bash
# Session 39: log σ −3.0 with β1 3.0·e^(−1) ≈ 1.1 at c = 4. β1 weighs D̂_KL(π_old‖π_θ), and for a Gaussian of fixed σ
# the same move of the mean costs (Δμ/σ)²/2: 2.7× more at log σ −3.0 than at −2.5. β1 1.1 keeps the preset's price
# of a mean move, so this run changes only what the noise explores (../sigma_-3.0_c4/ changed both).
# ../c4_variant.sh has the stages. Usage: run.sh SEED...
exec bash "$(dirname "$0")/../c4_variant.sh" runs/s39/sigma3_b1 "log sigma -3.0 beta1 1.1" \
  "beta1:1.1;policy_kwargs:dict(log_std_init=-3.0, noise_space='normalized', critic_lr_scale=10.0, noise_correlation=0.9)" "$@"
