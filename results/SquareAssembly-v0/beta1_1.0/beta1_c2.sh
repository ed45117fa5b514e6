#!/usr/bin/env bash
# s33: PAC-ACT at c = 2 (the zoo section as committed) with beta1 1.0 instead of 3.0 (the KL-to-BC weight; all else as
# committed), from the 12,000-step BC, 2.4e4 chunks; control: runs/s32/c2 (same seeds, lr 1e-6). Then the final
# model on the 150 test episodes. Usage: beta1_c2.sh SEED. Resumable (checkpoints every 2,000 chunks).
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/s33/beta1_1; mkdir -p $D; S=$1
RUN=$D/logs/pac_ppo/SquareAssembly-v0_s$S
if [ ! -e $RUN/final_model.zip ]; then
  t0=$(date +%s)
  .venv/bin/pacact train --algo pac_ppo --env SquareAssembly-v0 -conf zoo_configs/pac_ppo_cpu.yml \
    --pretrained runs/s31/bc600_12k -f $D/logs --seed $S -n 24000 --eval-freq 0 --save-freq 2000 --no-progress \
    -params "beta1:1.0" >> $D/train_s$S.log 2>&1
  echo "WALL train_s$S $(( $(date +%s) - t0 )) s" >> $D/timings.txt
fi
if [ ! -e $D/eval_s$S.json ]; then
  t0=$(date +%s)
  .venv/bin/python -c "
import json, sys
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$RUN/final_model.zip', 'PAC-ACT c=2 beta1 1.0 s$S final', 'SquareAssembly-v0', [22, 32, 42], 50, None))
json.dump(r, open('$D/eval_s$S.json', 'w'))
print('success', sum(e['success'] for e in r['episodes']) / len(r['episodes']))" >> $D/test_s$S.log 2>&1
  echo "WALL test_s$S $(( $(date +%s) - t0 )) s" >> $D/timings.txt
fi
echo DONE $S
