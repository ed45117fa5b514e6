#!/usr/bin/env bash
# s30: after bc.sh. Choose the BC on the 30 validation episodes (seed 1000; the higher of bc400 / bc600, a tie
# goes to bc600), then PAC-ACT from it, pac_ppo_cpu.yml unchanged, 1.2e4 chunks (as session 29's control from the
# 200-demonstration BC), seeds 22 / 32 / 42, final models on the 150 test episodes. Lane $1 (a | b):
#   a: train s22, test s22, train s42, test s42;   b: test bc600, test bc400, train s32, test s32.
set -uo pipefail
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
LANE=$1; R=runs/s30
wall() { echo "WALL $1 $(( $(date +%s) - $2 )) s" >> $R/timings.txt; }
rate() { .venv/bin/python -c "import json,sys; (r,)=json.load(open(sys.argv[1])).values(); e=r['per_episode']; print(sum(x['success'] for x in e)/len(e))" $1; }
until [ -e $R/val_bc400/results.json ] && [ -e $R/val_bc600/results.json ]; do sleep 15; done
# (As first run, both lanes made the choice at once; lane b read an empty choice, failed to train and was rerun:
# lane a alone chooses now, lane b waits for it.)
if [ $LANE = a ] && [ ! -e $R/chosen ]; then
  v4=$(rate $R/val_bc400/results.json); v6=$(rate $R/val_bc600/results.json)
  .venv/bin/python -c "import sys; print('bc400' if float(sys.argv[1]) > float(sys.argv[2]) else 'bc600')" $v4 $v6 > $R/chosen.tmp
  echo "validation bc400 $v4 bc600 $v6 -> $(cat $R/chosen.tmp)" >> $R/timings.txt; mv $R/chosen.tmp $R/chosen
fi
until [ -s $R/chosen ]; do sleep 5; done
BC=$R/$(cat $R/chosen); L=$R/logs/pac_ppo/SquareAssembly-v0
test_zip() {  # seed
  local out=$R/eval_s$1.json; [ -e $out ] && return; local s=$(date +%s)
  .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('${L}_s$1/final_model.zip', 'PAC-ACT s$1 final', 'SquareAssembly-v0', [22, 32, 42], 50, None))
open('$out.tmp', 'w').write(json.dumps(r))
" && mv $out.tmp $out
  wall test_s$1 $s
}
test_bc() {  # name
  local out=$R/eval_$1.json; [ -e $out ] && return; local s=$(date +%s)
  .venv/bin/python - <<PY
import json, torch
torch.set_num_threads(1)
from pacact_sb3.evaluation.rollout import evaluate
from pacact_sb3.evaluation.runners import LeRobotACTRunner
r = evaluate(LeRobotACTRunner("$R/$1", name="ACT (BC)"), "SquareAssembly-v0", seeds=[22, 32, 42], episodes=50, progress=False)
open("$out.tmp", "w").write(json.dumps(r.to_dict()))
PY
  mv $out.tmp $out; wall test_$1 $s
}
train() {  # seed
  [ -e ${L}_s$1/final_model.zip ] && return; local s=$(date +%s)
  .venv/bin/pacact train --algo pac_ppo --env SquareAssembly-v0 -conf zoo_configs/pac_ppo_cpu.yml --pretrained $BC \
    -f $R/logs --seed $1 -n 12000 --eval-freq 0 --save-freq 2000 --no-progress > $R/train_s$1.log 2>&1
  wall train_s$1 $s
}
if [ $LANE = a ]; then
  train 22; test_zip 22; train 42; test_zip 42
else
  test_bc bc600; test_bc bc400; train 32; test_zip 32
fi
echo DONE $LANE
