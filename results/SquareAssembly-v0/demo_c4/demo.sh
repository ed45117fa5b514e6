#!/usr/bin/env bash
# Session 35 (runs/demo_square_c4): `pacact demo` for Square at c = 4 (the zoo cpu section with n_action_steps 4
# instead of 2, as ../c4/c4.sh; the working tree's zoo file said 4 while this ran), its stages run in two lanes
# so that at most two processes share the 2 cores (the demo itself trains its three seeds at once). Every stage is
# the demo's own call with the demo's arguments, into the demo's run folder:
#   prep (lane a): `pacact demo --until evaluate-bc`: the 600 demonstrations (record_dataset, seed 0), square_cpu
#                  pretraining (12,000 steps, seed 0), the BC's 150 test episodes (eval_bc.json), timed into
#                  timings.json;
#   a: prep, then seed 22 (pacact train with the zoo cpu section at c = 4, validation every 6,000 chunks on 30
#      episodes), then the final test evaluations of seeds 22 and 32, the BC at c = 4 (bc_c4.sh), the best validated
#      models of seeds 22 and 32; b: waits for the BC, seed 32, then seed 42;
#   demo: waits for the three seeds and lane a, then `pacact demo`, which skips what exists and runs the export,
#      the evaluations still missing (seed 42's, two at a time) and the report. Resumable: rerun the same lanes.
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/demo_square_c4; E=SquareAssembly-v0; mkdir -p $D
# lane logs: $D/lane_<lane>.log (nohup bash demo.sh LANE > $D/lane_LANE.log 2>&1 &)
ARGS="--env $E --out $D --demonstrations 600 --pretrain-preset square_cpu --pretrain-steps 12000 --timesteps 24000
      --validation-freq 6000 --validation-episodes 30"
prep() {  # the demo's first three stages (session 35 ran the same calls from a copy of them; `--until` came later)
  [ -e $D/eval_bc.json ] && return
  .venv/bin/pacact demo $ARGS --until evaluate-bc >> $D/prep.log 2>&1
}
run_dir() { echo $D/logs/pac_ppo/${E}_s$1; }
train() {
  [ -e $(run_dir $1)/final_model.zip ] && return
  local t0=$(date +%s)
  .venv/bin/pacact train --algo pac_ppo --env $E -conf zoo_configs/pac_ppo_cpu.yml --pretrained $D/act -f $D/logs \
    --seed $1 -n 24000 --eval-freq 6000 --eval-episodes 30 --save-freq 2000 --no-progress \
    -params "env_wrapper:[{'pacact_sb3.ChunkStepWrapper': {'n_action_steps': 4}}]" >> $D/train_s$1.log 2>&1
  echo "WALL train_s$1 $(( $(date +%s) - t0 )) s" >> $D/wall.txt
}
evaluate() {  # kind seed: the demo's test evaluation of one model, written where the demo looks for it
  [ -e $D/eval_$1_s$2.json ] || [ ! -e $(run_dir $2)/$1_model.zip ] && return
  local t0=$(date +%s)
  .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$(run_dir $2)/$1_model.zip', 'PAC-ACT s$2 $1', '$E', [22, 32, 42], 50, None))
open('$D/eval_$1_s$2.json.tmp', 'w').write(json.dumps(r))" >> $D/eval.log 2>&1 && mv $D/eval_$1_s$2.json.tmp $D/eval_$1_s$2.json
  echo "WALL eval_$1_s$2 $(( $(date +%s) - t0 )) s" >> $D/wall.txt
}
case $1 in
  a) prep; train 22; evaluate final 22; evaluate final 32; bash results/SquareAssembly-v0/demo_c4/bc_c4.sh
     evaluate best 22; evaluate best 32 ;;
  b) until [ -e $D/eval_bc.json ]; do sleep 30; done
     train 32; train 42 ;;
  demo) until [ -e $(run_dir 42)/final_model.zip ] && grep -q "DONE a" $D/lane_a.log; do sleep 30; done
        .venv/bin/pacact demo $ARGS --results results >> $D/demo.log 2>&1 ;;
esac
echo DONE $1
