#!/usr/bin/env bash
# Square, one change against Square5 (seeds 22, 32): log σ −3.0 instead of −2.5 (normalised units, ρ 0.9), from the
# same BC, 1.2e4 chunks; then the final models and Square5's 12,000-chunk checkpoints on the 150 test episodes.
# Starts when the fresh-clone CI run is done. Rerun to resume.
set -uo pipefail
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
R=runs/s28/sigma3; A=runs/exp/Square5
mkdir -p $R
until grep -q "^RC" /tmp/ci.log 2>/dev/null; do sleep 15; done
train() { local s=$(date +%s); .venv/bin/pacact train --algo pac_ppo --env SquareAssembly-v0 -conf zoo_configs/pac_ppo_cpu.yml \
  --pretrained runs/s27/bc_cos_s0 -f $R/logs --seed $1 -n 12000 --eval-freq 3000 --eval-episodes 30 --save-freq 2000 \
  --no-progress -params "policy_kwargs:dict(log_std_init=-3.0, noise_space='normalized', critic_lr_scale=10.0, noise_correlation=0.9)"
  echo "WALL train s$1 $(( $(date +%s) - s ))"; }
ev() {  # zip out label
  [ -e $2 ] && return; local s=$(date +%s)
  .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$1', '$3', 'SquareAssembly-v0', [22, 32, 42], 50, None))
open('$2.tmp', 'w').write(json.dumps(r))
" && mv $2.tmp $2
  echo "WALL $3 $(( $(date +%s) - s ))"; }
L=$R/logs/pac_ppo/SquareAssembly-v0
( [ -e ${L}_s22/final_model.zip ] || train 22; ev ${L}_s22/final_model.zip $R/eval_sigma3_s22.json sigma3_s22
  ev $A/logs/pac_ppo/SquareAssembly-v0_s22/checkpoints/rl_model_12000_steps.zip $R/eval_square5_12k_s22.json square5_12k_s22 ) > $R/lane1.log 2>&1 &
( [ -e ${L}_s32/final_model.zip ] || train 32; ev ${L}_s32/final_model.zip $R/eval_sigma3_s32.json sigma3_s32
  ev $A/logs/pac_ppo/SquareAssembly-v0_s32/checkpoints/rl_model_12000_steps.zip $R/eval_square5_12k_s32.json square5_12k_s32 ) > $R/lane2.log 2>&1 &
wait
echo DONE
