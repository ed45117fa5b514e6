#!/usr/bin/env bash
# Session 55: a critic warm-up before PAC-ACT's actor moves, from the preset's BC (square_cpu_24k, seed 0,
# runs/s46/bc_24k_s0: 65.3 / 78.7 / 90.0% at c0 = 10 / c = 4 / c = 2; issue 13's BC + 25 = 90.3%).
# Why (measured before this run, critic_warmup/mechanism.txt): in the preset's runs from that BC the critic explains
# -0.09-0.04 of the return variance over the first 3 updates and 0.01-0.26 over the first sixth (16 updates =
# 4,096 chunks), 0.5-0.6 only in the second half, so a sixth of the actor's updates follow advantages from a critic
# that has not fitted yet. One change: `critic_warmup_steps: 4096` (PACPPO: for the first 16 rollouts only the value
# loss is trained, the actor and log sigma stay the BC), then the same 94 actor updates as the preset (N_CHUNKS
# 24,000 + 4,096). Everything else is the zoo cpu section as committed.
# Rule, written before any of its models existed: seeds 22 / 32 / 42 (then 52 as a lane frees), each final model on
# 60 validation episodes (reset seeds 1000·10⁴ + i; the preset's models: 55 / 54 / 56, ../execution_horizon_24k/)
# and on the 150 test episodes. The zoo cpu section adopts the warm-up only if its validation total over 22 / 32 / 42
# is above the preset's 165 / 180; the test figures are reported whatever they are, against the preset's models of
# the same seeds (87.3 / 88.0 / 86.0%, exact McNemar) and the BC at c0 = 10 / c = 4 / c = 2.
# Usage: run.sh SEED...   (one lane; at most two at once)
set -uo pipefail
cd "$(dirname "$0")/../../.."
D=${WARMUP_RUN:-runs/s55/warmup}
BC=runs/s46/bc_24k_s0 N_CHUNKS=28096 bash results/SquareAssembly-v0/c4_variant.sh $D "critic warm-up" \
  "critic_warmup_steps:4096" "$@"
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
for S in "$@"; do
  RUN=$D/logs/pac_ppo/SquareAssembly-v0_s$S
  if [ -e $RUN/final_model.zip ] && [ ! -e $D/val_final_s$S.json ]; then
    t0=$(date +%s)
    .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$RUN/final_model.zip', 'PAC-ACT critic warm-up s$S final', 'SquareAssembly-v0', [1000], 60, None))
open('$D/val_final_s$S.json.tmp', 'w').write(json.dumps(r))" >> $D/eval.log 2>&1 && mv $D/val_final_s$S.json.tmp $D/val_final_s$S.json
    echo "WALL val_final_s$S $(( $(date +%s) - t0 )) s" >> $D/wall.txt
  fi
done
echo DONE validation "$@"
