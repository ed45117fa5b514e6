#!/usr/bin/env bash
# Session 55's second rule, written after run.sh's rule had said "not adopted" (60-episode validation: warm-up 53 /
# 55 / 54 = 162 against the preset's 165; test 92.7 / 92.7 / 90.7% against 87.3 / 88.0 / 86.0%) and before any
# episode below ran. The 60 validation episodes sit at ~90% for both arms, so their total moves by ~6 episodes
# between two equal policies (the test's 35 / 13 paired wins / losses would be a 3-sigma difference): too few to
# decide. The larger validation: 150 new episodes per model (reset seeds 1001·10⁴ + i, 1002·10⁴ + i, 1003·10⁴ + i,
# i < 50; neither test nor the 60 validation episodes), the warm-up's and the preset's final models of seeds
# 22 / 32 / 42. The zoo cpu section adopts `critic_warmup_steps: 4096` (n_timesteps 28,096) if the warm-up's total
# over the 450 episodes is above the preset's; a tie keeps the preset. Whatever the outcome, the test figures stay
# as measured.
# Usage: validate150.sh ARM SEED...   ARM: warmup (runs/s55/warmup) or preset (runs/s46/rl_24k_s0)
set -uo pipefail
cd "$(dirname "$0")/../../.."; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
ARM=$1; shift
case $ARM in warmup) D=runs/s55/warmup ;; preset) D=runs/s46/rl_24k_s0 ;; *) echo "unknown arm $ARM"; exit 2 ;; esac
OUT=runs/s55/val150; mkdir -p $OUT
for S in "$@"; do
  F=$OUT/${ARM}_s$S.json
  [ -e $F ] && continue
  t0=$(date +%s)
  .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$D/logs/pac_ppo/SquareAssembly-v0_s$S/final_model.zip', '$ARM s$S final', 'SquareAssembly-v0',
                   [1001, 1002, 1003], 50, None))
open('$F.tmp', 'w').write(json.dumps(r))" >> $OUT/eval.log 2>&1 && mv $F.tmp $F
  echo "WALL val150_${ARM}_s$S $(( $(date +%s) - t0 )) s" >> $OUT/wall.txt
done
echo DONE $ARM "$@"
