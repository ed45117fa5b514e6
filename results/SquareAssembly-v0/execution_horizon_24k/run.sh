#!/usr/bin/env bash
# Session 47, no training: ../execution_horizon's protocol for the final models of the square_cpu_24k demo
# (runs/s47/demo_square_24k: PAC-ACT at c = 4, 2.4·10⁴ chunks, from the 24,000-step BC): exported to LeRobot
# checkpoints, run with n_action_steps 4 (as trained) or 2, chosen on 60 validation episodes per seed (reset seeds
# 1000·10⁴ + i, never a test episode), then the chosen one on the 150 test episodes. Rule fixed before the
# validation ran (and before the demo's models were in): the variant with more validation successes summed over
# seeds 22 / 32 / 42 goes to the test; a tie keeps 4.
# Usage: run.sh validate SEED...  |  run.sh test VARIANT SEED...
EXEC_DIR=runs/s47/exec RUNS_24K=runs/s47/demo_square_24k/logs/pac_ppo VARIANTS="c4 c2" \
  exec bash "$(dirname "$0")/../execution_horizon/run.sh" "$@"
