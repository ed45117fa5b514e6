#!/usr/bin/env bash
# Session 46, written once rl.sh's final models and the 24k BC's execution horizons were in: that BC executing 2
# actions per chunk scores 90.0% on the test episodes, above each PAC-ACT model at c = 4 (86.0-88.0%). Do the RL
# updates improve on the BC's best execution? PAC-ACT at c = 2 from the 24k BC (one change against the zoo preset:
# n_action_steps 2), 2.4·10⁴ chunks, final models (deployed at c = 2) on the 150 test episodes, paired with the BC at
# c = 2. Training seeds 22 / 32 (the session's time). Usage: rl_c2.sh SEED...
set -uo pipefail
cd "$(dirname "$0")/../../.."
BC=runs/s46/bc_24k exec bash results/SquareAssembly-v0/c4_variant.sh runs/s46/rl_24k_c2 "bc 24k c 2" \
  "env_wrapper:[{'pacact_sb3.ChunkStepWrapper': {'n_action_steps': 2}}]" "$@"
