#!/usr/bin/env bash
# s31: one change against session 30's runs from the 600-demonstration BC: the paper's 16 parallel envs instead of
# the cpu preset's 4 (-params n_envs:16), so each PPO update sees 16 x 64 = 1,024 chunks (~32 training episodes)
# instead of 256 (~8), at the same chunks in all: 23 updates x 1,024 = 23,552 chunks (control: 94 x 256 = 24,064).
# Everything else is pac_ppo_cpu.yml's SquareAssembly-v0 section. Final models on the 150 test episodes.
# Lane $1: a = seed 22 then 42, b = seed 32.
set -uo pipefail
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
LANE=$1; R=runs/s31; BC=runs/s30/bc600; L=$R/logs/pac_ppo/SquareAssembly-v0
wall() { echo "WALL $1 $(( $(date +%s) - $2 )) s" >> $R/timings.txt; }
train() {  # seed
  [ -e ${L}_s$1/final_model.zip ] && return; local s=$(date +%s)
  .venv/bin/pacact train --algo pac_ppo --env SquareAssembly-v0 -conf zoo_configs/pac_ppo_cpu.yml --pretrained $BC \
    -f $R/logs --seed $1 -n 23552 --eval-freq 0 --save-freq 2048 --no-progress -params n_envs:16 > $R/train_s$1.log 2>&1
  wall train_s$1 $s
}
test_zip() {  # seed
  local out=$R/eval_s$1.json; [ -e $out ] && return; local s=$(date +%s)
  .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('${L}_s$1/final_model.zip', 'PAC-ACT n16 s$1 final', 'SquareAssembly-v0', [22, 32, 42], 50, None))
open('$out.tmp', 'w').write(json.dumps(r))
" && mv $out.tmp $out
  wall test_s$1 $s
}
if [ $LANE = a ]; then
  train 22; test_zip 22; [ -e $R/skip42 ] || { train 42; test_zip 42; }
else
  train 32; test_zip 32
fi
echo DONE $LANE
