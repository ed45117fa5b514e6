#!/usr/bin/env bash
# Session 38: Square at c = 4 with learning_rate 2e-6 instead of 1e-6 (critic 10x as before); ../c4_variant.sh has
# the stages (BC, control, training length, test episodes). Usage: run.sh SEED...
exec bash "$(dirname "$0")/../c4_variant.sh" runs/s38/lr2e6 "lr 2e-6" "learning_rate:2e-6" "$@"
