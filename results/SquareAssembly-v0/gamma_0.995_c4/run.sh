#!/usr/bin/env bash
# Session 39: γ 0.995 instead of the paper's 0.99 at c = 4 (Γ = γ^4: 0.980 instead of 0.961 per chunk). Square's
# successful episodes take ~215 control steps, and its success bonus (5, the largest reward) seen from the start is
# worth 0.99^215 = 0.12 of itself at γ 0.99 against 0.995^215 = 0.34: the longer horizon lets the re-grasp and
# alignment states, 100-200 steps before success, see it. ../c4_variant.sh has the stages. Usage: run.sh SEED...
exec bash "$(dirname "$0")/../c4_variant.sh" runs/s39/gamma995 "gamma 0.995" "gamma:0.995" "$@"
