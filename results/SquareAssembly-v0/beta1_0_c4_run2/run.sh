#!/usr/bin/env bash
# Session 45: ../beta1_0_c4 run again (β1 = 0, the same BC, seeds and code; the runs are not bit-reproducible, so
# this is a second draw of the same recipe), through ../c4_variant.sh: 2.4·10⁴ chunks, then the final model on the
# 150 test episodes. Usage: run.sh SEED...  (one lane; at most two at once)
exec bash "$(dirname "$0")/../c4_variant.sh" runs/s45/beta1_0_run2 "beta1 0 run 2" "beta1:0.0" "$@"
