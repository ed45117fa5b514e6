#!/usr/bin/env bash
# s32: the c = 2 runs (rl_c2.sh) continued from their 2.4e4-chunk final models to 4.8e4 chunks, i.e. 9.6e4 control
# steps, as many as the c = 8 runs' 1.2e4 chunks (constant learning rate, so a continued run is one run), each in a
# copy of its run folder (runs/s32/c2_longer), then the 150 test episodes. Usage: longer_c2.sh SEED [SEED...].
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
A=runs/s32/c2; R=runs/s32/c2_longer; BC=runs/s31/bc600_12k; mkdir -p $R
for S in "$@"; do
  L=$R/logs/pac_ppo/SquareAssembly-v0_s$S
  until [ -e $A/eval_s$S.json ]; do sleep 15; done
  if [ ! -e $L ]; then
    mkdir -p $L/checkpoints
    cp -r $A/logs/pac_ppo/SquareAssembly-v0_s$S/{config.yml,tb} $L/
    cp $A/logs/pac_ppo/SquareAssembly-v0_s$S/final_model.zip $L/checkpoints/rl_model_24000_steps.zip
  fi
  if [ ! -e $L/final_model.zip ]; then
    s=$(date +%s)
    .venv/bin/pacact train --algo pac_ppo --env SquareAssembly-v0 -conf zoo_configs/pac_ppo_cpu.yml --pretrained $BC \
      -f $R/logs --seed $S -n 48000 --eval-freq 0 --save-freq 4000 --no-progress \
      -params "env_wrapper:[{'pacact_sb3.ChunkStepWrapper': {'n_action_steps': 2}}]" > $R/train_s$S.log 2>&1
    echo "WALL longer_train_s$S $(( $(date +%s) - s )) s" >> $R/timings.txt
  fi
  if [ ! -e $R/eval_s$S.json ]; then
    s=$(date +%s)
    .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$L/final_model.zip', 'PAC-ACT c=2 s$S final (4.8e4)', 'SquareAssembly-v0', [22, 32, 42], 50, None))
open('$R/eval_s$S.json.tmp', 'w').write(json.dumps(r))
" && mv $R/eval_s$S.json.tmp $R/eval_s$S.json
    echo "WALL longer_test_s$S $(( $(date +%s) - s )) s" >> $R/timings.txt
  fi
  echo DONE $S
done
