#!/usr/bin/env bash
# Session 39: PAC-ACT at c = 2 from ../c4_4.8e4's BC (runs/c4_48k/act), whose execution of 2 actions per chunk scores
# 83.3% on the test episodes (../execution_horizon/): do the RL updates improve on the BC's best execution? One change
# against the zoo preset (c = 2 instead of 4); ../c4_variant.sh has the stages. Usage: run.sh SEED...
exec bash "$(dirname "$0")/../c4_variant.sh" runs/s39/c2 "c 2" \
  "env_wrapper:[{'pacact_sb3.ChunkStepWrapper': {'n_action_steps': 2}}]" "$@"
