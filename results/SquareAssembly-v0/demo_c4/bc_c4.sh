#!/usr/bin/env bash
# s35: the demo's BC (runs/demo_square_c4/act) run by LeRobot with n_action_steps 4 (a copy with it in config.json):
# the policy PAC-ACT at c = 4 starts from, on the same 150 test episodes.
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/demo_square_c4
[ -e $D/eval_bc_c4.json ] && exit 0
[ -e $D/bc_c4 ] || { cp -r $D/act $D/bc_c4 && .venv/bin/python -c "
import json; p = '$D/bc_c4/config.json'; c = json.load(open(p)); c['n_action_steps'] = 4
json.dump(c, open(p, 'w'), indent=4)"; }
s=$(date +%s)
.venv/bin/python - <<PY
import json, torch
torch.set_num_threads(1)
from pacact_sb3.evaluation.rollout import evaluate
from pacact_sb3.evaluation.runners import LeRobotACTRunner
r = evaluate(LeRobotACTRunner("$D/bc_c4", name="ACT (BC) n_action_steps 4"), "SquareAssembly-v0", seeds=[22, 32, 42],
             episodes=50, progress=False)
open("$D/eval_bc_c4.json.tmp", "w").write(json.dumps(r.to_dict()))
PY
mv $D/eval_bc_c4.json.tmp $D/eval_bc_c4.json && echo "WALL test_bc_c4 $(( $(date +%s) - s )) s" >> $D/wall.txt
