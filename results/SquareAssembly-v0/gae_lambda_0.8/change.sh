#!/usr/bin/env bash
# s29 change lane: one change against runs/s29/control (same BC, same seeds 22 then 32, 1.2e4 chunks), then the test evals.
# argv: name, then the -params overrides
set -uo pipefail
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
NAME=$1; shift
R=runs/s29/$NAME; BC=runs/s29/bc_cos_s0
mkdir -p $R
train() { local s=$(date +%s); .venv/bin/pacact train --algo pac_ppo --env SquareAssembly-v0 -conf zoo_configs/pac_ppo_cpu.yml \
  --pretrained $BC -f $R/logs --seed $1 -n 12000 --eval-freq 3000 --eval-episodes 30 --save-freq 2000 --no-progress -params "${PARAMS[@]}"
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
PARAMS=("$@")
L=$R/logs/pac_ppo/SquareAssembly-v0
for S in 22 32; do [ -e ${L}_s$S/final_model.zip ] || train $S; done
for S in 22 32; do ev ${L}_s$S/final_model.zip $R/eval_s$S.json ${NAME}_s$S; done
echo DONE
