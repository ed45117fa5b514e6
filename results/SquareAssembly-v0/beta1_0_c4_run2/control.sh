#!/usr/bin/env bash
# Session 45: the zoo preset (β1 = 3.0, as committed) on run.sh's training seeds, the same-seed control of this run,
# through ../c4_variant.sh (2.4·10⁴ chunks, final model on the 150 test episodes). Started after switch_rule.py's
# rule was written; it is not part of the rule. Usage: control.sh SEED...  (one lane; at most two at once)
exec bash "$(dirname "$0")/../c4_variant.sh" runs/s45/control_run2 "preset" "beta1:3.0" "$@"
