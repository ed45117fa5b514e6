#!/usr/bin/env bash
# Session 55, written after seeds 22 / 32 had scored 92.7 / 92.7% on the test episodes (the preset's models 87.3 /
# 88.0%) and before seed 42's model existed: a second draw, training seeds 52 / 62, the same run.sh unchanged, each
# final model on the same 150 test episodes and 60 validation episodes. Reported whatever they score, beside the
# preset's models of these seeds (session 46: 90.7 / 88.0%; five models 88.0% +- 1.5%): five warm-up models against
# five preset models (Welch); bc_levers/summary.json keeps no per-episode outcomes of seeds 52 / 62's preset models,
# so these are paired with the BC only. The adoption rule stays run.sh's (the validation total over 22 / 32 / 42);
# this draw does not enter it.
# Usage: second_draw.sh SEED...   (one lane)
exec bash "$(dirname "$0")/run.sh" "$@"
