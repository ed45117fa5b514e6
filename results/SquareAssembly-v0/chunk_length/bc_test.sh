#!/usr/bin/env bash
# s32: the 12,000-step BC (runs/s31/bc600_12k) run by LeRobot with n_action_steps N (the c-sweep copies in
# runs/s32/c_sweep/cN), on the 150 test episodes (50 x seeds 22 / 32 / 42). Usage: bc_test.sh c2 [c4 ...]
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
R=runs/s32
for v in "$@"; do
  [ -e $R/eval_bc_$v.json ] && continue
  s=$(date +%s)
  .venv/bin/python - <<PY
import json, torch
torch.set_num_threads(1)
from pacact_sb3.evaluation.rollout import evaluate
from pacact_sb3.evaluation.runners import LeRobotACTRunner
r = evaluate(LeRobotACTRunner("$R/c_sweep/$v", name="ACT (BC) n_action_steps ${v#c}"), "SquareAssembly-v0", seeds=[22, 32, 42], episodes=50, progress=False)
open("$R/eval_bc_$v.json.tmp", "w").write(json.dumps(r.to_dict()))
PY
  mv $R/eval_bc_$v.json.tmp $R/eval_bc_$v.json && echo "WALL test_bc_$v $(( $(date +%s) - s )) s" >> $R/timings.txt
done
echo DONE bc_test
