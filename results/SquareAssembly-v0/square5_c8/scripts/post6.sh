#!/usr/bin/env bash
# Test evaluations of Square6's final and best models (eval_{final,best}_s{seed}.json, as the demo makes them), at
# most two heavy processes beside square6.sh: one lane evaluates seeds 22 and 32 once both are trained (when lane 2
# of square6.sh is free), the other seed 42 once it is. Then `pacact demo` skips every stage and writes the report.
set -uo pipefail
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
R=runs/exp/Square6
trained() { [ -e $R/logs/pac_ppo/SquareAssembly-v0_s$1/final_model.zip ]; }
ev() {  # kind seed
  local out=$R/eval_$1_s$2.json
  [ -e $out ] && return
  s=$(date +%s)
  .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$R/logs/pac_ppo/SquareAssembly-v0_s$2/$1_model.zip', 'PAC-ACT s$2 $1', 'SquareAssembly-v0', [22, 32, 42], 50, None))
open('$out.tmp', 'w').write(json.dumps(r))
" && mv $out.tmp $out
  echo "WALL eval_$1_s$2 $(( $(date +%s) - s ))"
}
(
  until trained 22 && trained 32; do sleep 15; done
  ev final 32; ev final 22; ev best 32; ev best 22
) > $R/post2.log 2>&1 &
(
  until trained 42; do sleep 15; done
  ev final 42
) > $R/post1.log 2>&1 &
wait
ev best 42 > $R/post1b.log 2>&1
s=$(date +%s)
.venv/bin/pacact demo --env SquareAssembly-v0 --out $R --results $R/results --demonstrations 200 --pretrain-preset square_cpu \
  --pretrain-steps 6000 --timesteps 40000 --validation-freq 3000 --validation-episodes 30
echo "WALL demo $(( $(date +%s) - s ))"
echo DONE
