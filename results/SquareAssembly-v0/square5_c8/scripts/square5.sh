#!/usr/bin/env bash
# Square PAC-ACT (issue 13) from the cosine-decay BC, two lanes (two cores): lane 1 seeds 22 then 42; lane 2 seed 32
# (after the constant-lr control's pretraining), then the BC's test evaluation and the controls' evaluations.
# Finally `pacact demo` on the folder: it skips the done stages, evaluates the final and best models, writes the report.
# Resumable: rerun the same script. argv: the chosen BC checkpoint folder.
set -uo pipefail
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
BC=$1
R=runs/exp/Square5
P=.venv/bin/pacact
mkdir -p $R
[ -e $R/dataset ] || ln -s ../../dp/Square/dataset $R/dataset
[ -e $R/act ] || cp -r $BC $R/act
train() { $P train --algo pac_ppo --env SquareAssembly-v0 -conf zoo_configs/pac_ppo_cpu.yml --pretrained $R/act \
  -f $R/logs --seed $1 -n 24000 --eval-freq 3000 --eval-episodes 30 --save-freq 2000 --no-progress; }
done_() { [ -e $R/logs/pac_ppo/SquareAssembly-v0_s$1/final_model.zip ]; }
(
  s=$(date +%s); done_ 22 || train 22; echo "WALL s22 $(( $(date +%s) - s ))"
  s=$(date +%s); done_ 42 || train 42; echo "WALL s42 $(( $(date +%s) - s ))"
) > $R/lane1.log 2>&1 &
(
  while kill -0 $(cat runs/s27/bc_queue.pid) 2>/dev/null; do sleep 10; done
  s=$(date +%s); done_ 32 || train 32; echo "WALL s32 $(( $(date +%s) - s ))"
  s=$(date +%s)
  [ -e $R/eval_bc.json ] || .venv/bin/python - <<PY
import json, torch
torch.set_num_threads(1)
from pacact_sb3.evaluation.rollout import evaluate
from pacact_sb3.evaluation.runners import LeRobotACTRunner
r = evaluate(LeRobotACTRunner("$R/act", name="ACT (BC)"), "SquareAssembly-v0", seeds=[22, 32, 42], episodes=50, progress=False)
open("$R/eval_bc.json", "w").write(json.dumps(r.to_dict()))
print("BC test success", r.to_dict().get("success_rate"))
PY
  echo "WALL eval_bc $(( $(date +%s) - s ))"; s=$(date +%s)
  [ -e runs/s27/val_bc_const_s1 ] || $P eval --env SquareAssembly-v0 --policy runs/s27/bc_const_s1 --episodes 30 --seeds 1000 --out runs/s27/val_bc_const_s1
  echo "WALL val_const_s1 $(( $(date +%s) - s ))"
) > $R/lane2.log 2>&1 &
wait
s=$(date +%s)
$P demo --env SquareAssembly-v0 --out $R --results $R/results --demonstrations 200 --pretrain-preset square_cpu \
  --pretrain-steps 6000 --timesteps 24000 --validation-freq 3000 --validation-episodes 30
echo "WALL demo $(( $(date +%s) - s ))"
echo DONE
