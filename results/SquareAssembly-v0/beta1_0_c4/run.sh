#!/usr/bin/env bash
# One change against the c = 4 preset (session 44): β1 = 0 (no KL term to π_old) instead of the paper's 3.0, through
# ../c4_variant.sh: from ../c4_4.8e4's BC, 2.4·10⁴ chunks, then the final model on the 150 test episodes. The control
# is ../c4_4.8e4's 2.4·10⁴-chunk checkpoint of the same seed. Usage: run.sh SEED...  (one lane; at most two at once)
exec bash "$(dirname "$0")/../c4_variant.sh" runs/s44/beta1_0 "beta1 0" "beta1:0.0" "$@"
