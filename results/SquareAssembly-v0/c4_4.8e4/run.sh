#!/usr/bin/env bash
# Session 37: does Square at c = 4 keep rising past 2.4·10⁴ chunks? The demo's stages of ../demo_c4/demo.sh (the same
# 600 demonstrations, square_cpu BC, zoo cpu section, now at c = 4 by itself), rebuilt in a new run folder (session
# 36's continuation was lost with its machine), then seeds 22 and 32 trained in one go to 4.8·10⁴ chunks (1.9·10⁵
# control steps; the paper's budget is ~3.2·10⁵), no validation (final models only), a checkpoint every 2,000 chunks.
# Then each seed's final model and its 2.4·10⁴-chunk checkpoint on the 150 test episodes. Two lanes (a: prep, seed 22;
# b: seed 32), at most two processes on the 2 cores. Resumable: rerun the same lanes. Session 38 added lane c (seed
# 42, the same way, beside other work).
#   nohup bash results/SquareAssembly-v0/c4_4.8e4/run.sh a > runs/c4_48k_lane_a.log 2>&1 &
set -uo pipefail
cd "$(dirname "$0")/../../.."; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/c4_48k; E=SquareAssembly-v0; mkdir -p $D
prep() {  # the demo's collect and pretrain stages (session 37 ran the same calls from a copy of them)
  [ -e $D/act ] && return
  .venv/bin/pacact demo --env $E --out $D --demonstrations 600 --pretrain-preset square_cpu --pretrain-steps 12000 \
    --until pretrain >> $D/prep.log 2>&1
}
run_dir() { echo $D/logs/pac_ppo/${E}_s$1; }
train() {
  [ -e $(run_dir $1)/final_model.zip ] && return
  local t0=$(date +%s)
  .venv/bin/pacact train --algo pac_ppo --env $E -conf zoo_configs/pac_ppo_cpu.yml --pretrained $D/act -f $D/logs \
    --seed $1 -n 48000 --eval-freq 0 --save-freq 2000 --no-progress >> $D/train_s$1.log 2>&1
  echo "WALL train_s$1 $(( $(date +%s) - t0 )) s" >> $D/wall.txt
}
evaluate() {  # name model seed: one model on the 150 test episodes -> $D/eval_<name>_s<seed>.json
  [ -e $D/eval_$1_s$3.json ] || [ ! -e $2 ] && return
  local t0=$(date +%s)
  .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$2', 'PAC-ACT s$3 $1', '$E', [22, 32, 42], 50, None))
open('$D/eval_$1_s$3.json.tmp', 'w').write(json.dumps(r))" >> $D/eval.log 2>&1 && mv $D/eval_$1_s$3.json.tmp $D/eval_$1_s$3.json
  echo "WALL eval_$1_s$3 $(( $(date +%s) - t0 )) s" >> $D/wall.txt
}
lane() {  # seed
  train $1; evaluate final $(run_dir $1)/final_model.zip $1
  evaluate 24k $(run_dir $1)/checkpoints/rl_model_24000_steps.zip $1
}
case $1 in
  a) prep; lane 22 ;;
  b) until [ -e $D/act/model.safetensors ]; do sleep 30; done
     lane 32 ;;
  c) lane 42 ;;
esac
echo DONE $1
