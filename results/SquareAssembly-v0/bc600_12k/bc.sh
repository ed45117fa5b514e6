#!/usr/bin/env bash
# s31: the two open BC questions of session 30 on the 600-demonstration dataset (runs/s30/dataset600), then each
# BC's validation (30 episodes, seed 1000) and its 150 test episodes.
#   a: square_cpu with 12,000 steps and the cosine over 12,000 (4.1 passes; the preset's 6,000 are 2.1), seed 0
#   b: gradient_agreement on session 30's seed-22 model at 1.2e4 chunks; then square_cpu unchanged, training seed 1
#      (is 600's 43.3% the data or the lottery of one BC run?)
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
LANE=$1; R=runs/s31; D=runs/s30/dataset600
wall() { echo "WALL $1 $(( $(date +%s) - $2 )) s" >> $R/timings.txt; }
bc() {  # name steps seed
  local s=$(date +%s)
  [ -e $R/$1/model.safetensors ] || .venv/bin/python - <<PY > $R/pretrain_$1.log 2>&1
from dataclasses import replace
from pacact_sb3.pretrain import PRESETS, pretrain
p = PRESETS["square_cpu"]
preset = p if $2 == p.steps else replace(p, name="square_cpu_$2", steps=$2, scheduler={**p.scheduler, "num_decay_steps": $2})
pretrain("$D", "$R/$1", preset=preset, seed=$3, progress=True)
PY
  wall pretrain_$1 $s; s=$(date +%s)
  .venv/bin/pacact eval --env SquareAssembly-v0 --policy $R/$1 --episodes 30 --seeds 1000 --out $R/val_$1 > $R/val_$1.log 2>&1
  wall val_$1 $s; s=$(date +%s)
  .venv/bin/python - <<PY
import json, torch
torch.set_num_threads(1)
from pacact_sb3.evaluation.rollout import evaluate
from pacact_sb3.evaluation.runners import LeRobotACTRunner
r = evaluate(LeRobotACTRunner("$R/$1", name="ACT (BC)"), "SquareAssembly-v0", seeds=[22, 32, 42], episodes=50, progress=False)
open("$R/eval_$1.json.tmp", "w").write(json.dumps(r.to_dict()))
PY
  mv $R/eval_$1.json.tmp $R/eval_$1.json; wall test_$1 $s
}
if [ $LANE = a ]; then
  bc bc600_12k 12000 0
else
  s=$(date +%s)
  .venv/bin/python benchmarks/gradient_agreement.py runs/s30/logs/pac_ppo/SquareAssembly-v0_s22/final_model.zip \
    --env SquareAssembly-v0 --rollouts 16 > $R/gradient_agreement_s22.txt 2>&1
  wall gradient_agreement_s22 $s
  bc bc600_s1 6000 1
fi
echo DONE $LANE
