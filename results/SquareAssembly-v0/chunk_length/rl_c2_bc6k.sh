#!/usr/bin/env bash
# s32: rl_c2.sh from the 6,000-step 600-demonstration BC (runs/s30/bc600, seed 0: 43.3% at c0 = 10, 59.3% at c = 2)
# instead of the 12,000-step one: does post-training at c = 2 add more to a weaker BC? Usage: rl_c2_bc6k.sh SEED.
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
S=$1; R=runs/s32/c2_bc6k; BC=runs/s30/bc600; L=$R/logs/pac_ppo/SquareAssembly-v0_s$S; mkdir -p $R
wall() { echo "WALL $1 $(( $(date +%s) - $2 )) s" >> $R/timings.txt; }
s=$(date +%s)
[ -e $L/final_model.zip ] || .venv/bin/pacact train --algo pac_ppo --env SquareAssembly-v0 \
  -conf zoo_configs/pac_ppo_cpu.yml --pretrained $BC -f $R/logs --seed $S -n 24000 --eval-freq 0 --save-freq 2000 \
  --no-progress -params "env_wrapper:[{'pacact_sb3.ChunkStepWrapper': {'n_action_steps': 2}}]" > $R/train_s$S.log 2>&1
wall train_s$S $s; s=$(date +%s)
out=$R/eval_s$S.json
[ -e $out ] || .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$L/final_model.zip', 'PAC-ACT c=2 (BC 6k) s$S final', 'SquareAssembly-v0', [22, 32, 42], 50, None))
open('$out.tmp', 'w').write(json.dumps(r))
" && mv $out.tmp $out
wall test_s$S $s
echo DONE $S
