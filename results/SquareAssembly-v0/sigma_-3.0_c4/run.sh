#!/usr/bin/env bash
# Session 38: Square at c = 4 with log σ −3.0 instead of −2.5 (normalised action units; the other policy_kwargs as
# the zoo section has them); ../c4_variant.sh has the stages. Usage: run.sh SEED...
exec bash "$(dirname "$0")/../c4_variant.sh" runs/s38/sigma3 "log sigma -3.0" \
  "policy_kwargs:dict(log_std_init=-3.0, noise_space='normalized', critic_lr_scale=10.0, noise_correlation=0.9)" "$@"
