#!/usr/bin/env bash
# Session 45: ../beta1_0_c4 replicated on three other training seeds (52 / 62 / 72: independent draws of the same
# recipe, same BC and code), through ../c4_variant.sh: β1 = 0, 2.4·10⁴ chunks, then the final model on the same 150
# test episodes (reset seeds 22 / 32 / 42). Usage: run.sh SEED...  (one lane; at most two at once)
# Rule fixed before these runs ended: the zoo cpu section switches to β1 = 0 if this run's mean is above the nine
# β1 = 3 models of the same BC at 2.4·10⁴ chunks (../demo_c4, ../c4_4.8e4, ../../reproduce: 81.2%) and the six β1 = 0
# models (../beta1_0_c4 and these) are above those nine in a two-sided Welch t-test over models at p < 0.05.
exec bash "$(dirname "$0")/../c4_variant.sh" runs/s45/beta1_0_run2 "beta1 0" "beta1:0.0" "$@"
