#!/usr/bin/env bash
# Session 38: Square at c = 4 (the zoo section as committed) with learning_rate 2e-6 instead of 1e-6 (critic 10x as
# before), from ../c4_4.8e4's BC (runs/c4_48k/act), 2.4·10⁴ chunks, no validation. Control: the same BC and seeds at
# lr 1e-6, ../c4_4.8e4's 2.4·10⁴-chunk checkpoints (a 4.8·10⁴ run is a 2.4·10⁴ run up to there: constant lr, no
# validation). Then the final model on the 150 test episodes. Usage: run.sh SEED... (the seeds one after another;
# at most two lanes beside each other on 2 cores). Resumable (checkpoints every 2,000 chunks).
set -uo pipefail
cd "$(dirname "$0")/../../.."; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/s38/lr2e6; E=SquareAssembly-v0; mkdir -p $D
for S in "$@"; do
  RUN=$D/logs/pac_ppo/${E}_s$S
  if [ ! -e $RUN/final_model.zip ]; then
    t0=$(date +%s)
    .venv/bin/pacact train --algo pac_ppo --env $E -conf zoo_configs/pac_ppo_cpu.yml --pretrained runs/c4_48k/act \
      -f $D/logs --seed $S -n 24000 --eval-freq 0 --save-freq 2000 --no-progress -params "learning_rate:2e-6" \
      >> $D/train_s$S.log 2>&1
    echo "WALL train_s$S $(( $(date +%s) - t0 )) s" >> $D/wall.txt
  fi
  if [ -e $RUN/final_model.zip ] && [ ! -e $D/eval_final_s$S.json ]; then
    t0=$(date +%s)
    .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$RUN/final_model.zip', 'PAC-ACT lr 2e-6 s$S final', '$E', [22, 32, 42], 50, None))
open('$D/eval_final_s$S.json.tmp', 'w').write(json.dumps(r))" >> $D/eval.log 2>&1 && mv $D/eval_final_s$S.json.tmp $D/eval_final_s$S.json
    echo "WALL eval_final_s$S $(( $(date +%s) - t0 )) s" >> $D/wall.txt
  fi
done
echo DONE "$@"
