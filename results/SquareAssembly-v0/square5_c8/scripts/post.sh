#!/usr/bin/env bash
# Test evaluations of Square5's final and best models as the demo makes them (eval_{final,best}_s{seed}.json), two
# lanes at most: lane 2's tail (after its BC evaluations) takes seeds 22 and 32 and then the BC controls; lane 1's
# tail takes seed 42 once it is trained. Then `pacact demo` skips every stage and writes the report.
set -uo pipefail
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
R=runs/exp/Square5
ev() {  # kind seed
  local out=$R/eval_$1_s$2.json
  [ -e $out ] && return
  s=$(date +%s)
  .venv/bin/python -c "
import json, sys
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$R/logs/pac_ppo/SquareAssembly-v0_s$2/$1_model.zip', 'PAC-ACT s$2 $1', 'SquareAssembly-v0', [22, 32, 42], 50, None))
open('$out.tmp', 'w').write(json.dumps(r))
" && mv $out.tmp $out
  echo "WALL eval_$1_s$2 $(( $(date +%s) - s ))"
}
(
  until grep -q "WALL val_const_s1" $R/lane2.log 2>/dev/null; do sleep 15; done
  ev final 22; ev final 32; ev best 22; ev best 32
  s=$(date +%s)
  [ -e runs/s27/test_bc_controls ] || .venv/bin/pacact eval --env SquareAssembly-v0 --compare runs/s27/bc_cos_s1 runs/s27/bc_const_s1 --episodes 50 --seeds 22 32 42 --out runs/s27/test_bc_controls
  echo "WALL test_bc_controls $(( $(date +%s) - s ))"
) > runs/s27/post2.log 2>&1 &
(
  until grep -q "WALL s42" $R/lane1.log 2>/dev/null; do sleep 15; done
  ev final 42; ev best 42
) > runs/s27/post1.log 2>&1 &
wait
s=$(date +%s)
.venv/bin/pacact demo --env SquareAssembly-v0 --out $R --results $R/results --demonstrations 200 --pretrain-preset square_cpu \
  --pretrain-steps 6000 --timesteps 24000 --validation-freq 3000 --validation-episodes 30
echo "WALL demo $(( $(date +%s) - s ))"
echo DONE
