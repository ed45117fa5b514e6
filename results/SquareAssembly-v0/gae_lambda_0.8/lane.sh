#!/usr/bin/env bash
# s29 lane (replaces control.sh / change.sh after their s22 training started): wait for s22's training, evaluate
# its final model on the 150 test episodes, then train s32 (no validation, for time) and evaluate it.
# argv: run folder name (control | lambda0.8), the pid of its running s22 training, then the -params overrides.
set -uo pipefail
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
NAME=$1; PID=$2; shift 2
R=runs/s29/$NAME; BC=runs/s29/bc_cos_s0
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
while kill -0 $PID 2>/dev/null; do sleep 10; done
ev ${L}_s22/final_model.zip $R/eval_s22.json ${NAME}_s22
if [ ! -e ${L}_s32/final_model.zip ]; then
  s=$(date +%s)
  .venv/bin/pacact train --algo pac_ppo --env SquareAssembly-v0 -conf zoo_configs/pac_ppo_cpu.yml --pretrained $BC \
    -f $R/logs --seed 32 -n 12000 --eval-freq 0 --save-freq 2000 --no-progress ${1:+-params "$@"}
  echo "WALL train s32 $(( $(date +%s) - s ))"
fi
ev ${L}_s32/final_model.zip $R/eval_s32.json ${NAME}_s32
echo DONE
