#!/usr/bin/env bash
# Session 45: ../beta1_0_c4 replicated on three other training seeds (52 / 62 / 72: independent draws of the same
# recipe, same BC and code), through ../c4_variant.sh: β1 = 0, 2.4·10⁴ chunks, then the final model on the same 150
# test episodes (reset seeds 22 / 32 / 42). Usage: run.sh SEED...  (one lane; at most two at once)
exec bash "$(dirname "$0")/../c4_variant.sh" runs/s45/beta1_0_run2 "beta1 0" "beta1:0.0" "$@"
