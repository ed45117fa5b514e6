#!/usr/bin/env bash
# Session 45, no training: ../execution_horizon's protocol for the β1 = 0 models (../beta1_0_c4 at 2.4·10⁴ chunks,
# ../beta1_0_c4_4.8e4 at 4.8·10⁴): exported to LeRobot checkpoints, run with n_action_steps 4 (as trained) or 2,
# chosen on 60 validation episodes per seed, then the chosen one on the 150 test episodes. Temporal ensembling, which
# lost 19 of 60 validation episodes on the preset's models, is not run again. Rule fixed before the validation ran:
# the variant with more validation successes summed over seeds 22 / 32 / 42 goes to the test; a tie keeps 4.
# Usage: run.sh validate SEED...  |  run.sh test VARIANT SEED...  |  run.sh test-final VARIANT SEED...
EXEC_DIR=runs/s45/exec RUNS_24K=runs/s44/beta1_0/logs/pac_ppo RUNS_48K=runs/s45/beta1_0_48k/logs/pac_ppo \
  VARIANTS="c4 c2" exec bash "$(dirname "$0")/../execution_horizon/run.sh" "$@"
