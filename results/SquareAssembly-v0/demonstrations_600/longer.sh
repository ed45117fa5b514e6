#!/usr/bin/env bash
# s30: seeds 22 and 32 from the 600-demonstration BC continued from their 1.2e4-chunk final models to 2.4e4 chunks
# (the zoo file's SquareAssembly-v0 budget), each in a copy of its run folder (runs/s30/longer), then the 150 test
# episodes. Lane $1 = seed; it starts once that seed's lane of rl.sh is done (a: s22 then s42, b: s32).
set -uo pipefail
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
S=$1; A=runs/s30; R=runs/s30/longer; L=$R/logs/pac_ppo/SquareAssembly-v0_s$S
case $S in 22) LOG=$A/rl_a.log; LANE=a ;; *) LOG=$A/rl_b2.log; LANE=b ;; esac
until grep -q "DONE $LANE" $LOG; do sleep 15; done
if [ ! -e $L ]; then
  mkdir -p $L/checkpoints
  cp -r $A/logs/pac_ppo/SquareAssembly-v0_s$S/{config.yml,tb} $L/
  cp $A/logs/pac_ppo/SquareAssembly-v0_s$S/final_model.zip $L/checkpoints/rl_model_12032_steps.zip
fi
if [ ! -e $L/final_model.zip ]; then
  s=$(date +%s)
  .venv/bin/pacact train --algo pac_ppo --env SquareAssembly-v0 -conf zoo_configs/pac_ppo_cpu.yml --pretrained $A/bc600 \
    -f $R/logs --seed $S -n 24000 --eval-freq 0 --save-freq 2000 --no-progress > $R/train_s$S.log 2>&1
  echo "WALL longer_train_s$S $(( $(date +%s) - s )) s" >> $A/timings.txt
fi
if [ ! -e $R/eval_s$S.json ]; then
  s=$(date +%s)
  .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$L/final_model.zip', 'PAC-ACT s$S final (2.4e4)', 'SquareAssembly-v0', [22, 32, 42], 50, None))
open('$R/eval_s$S.json.tmp', 'w').write(json.dumps(r))
" && mv $R/eval_s$S.json.tmp $R/eval_s$S.json
  echo "WALL longer_test_s$S $(( $(date +%s) - s )) s" >> $A/timings.txt
fi
echo DONE $S
