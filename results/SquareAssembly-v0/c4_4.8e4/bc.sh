#!/usr/bin/env bash
# Session 37: the rebuilt BC (runs/c4_48k/act) on the 150 test episodes, as LeRobot runs it (`bc.sh 10`: its
# c0 = 10 -> eval_bc.json) or executing c actions per chunk (`bc.sh 4`: a copy with n_action_steps 4 in config.json,
# the policy PAC-ACT at c = 4 starts from -> eval_bc_c4.json), as ../demo_c4/bc_c4.sh.
set -uo pipefail
cd "$(dirname "$0")/../../.."; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/c4_48k; C=$1
if [ "$C" = 10 ]; then M=$D/act; OUT=$D/eval_bc.json; NAME="ACT (BC)"
else M=$D/bc_c$C; OUT=$D/eval_bc_c$C.json; NAME="ACT (BC) n_action_steps $C"
  [ -e $M ] || { cp -r $D/act $M && .venv/bin/python -c "
import json; p = '$M/config.json'; c = json.load(open(p)); c['n_action_steps'] = $C
json.dump(c, open(p, 'w'), indent=4)"; }
fi
[ -e $OUT ] && exit 0
s=$(date +%s)
.venv/bin/python - <<PY
import json, torch
torch.set_num_threads(1)
from pacact_sb3.evaluation.rollout import evaluate
from pacact_sb3.evaluation.runners import LeRobotACTRunner
r = evaluate(LeRobotACTRunner("$M", name="$NAME"), "SquareAssembly-v0", seeds=[22, 32, 42], episodes=50, progress=False)
open("$OUT.tmp", "w").write(json.dumps(r.to_dict()))
PY
mv $OUT.tmp $OUT && echo "WALL $(basename $OUT .json) $(( $(date +%s) - s )) s" >> $D/wall.txt
