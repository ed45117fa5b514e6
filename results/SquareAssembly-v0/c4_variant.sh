#!/usr/bin/env bash
# One change against the c = 4 preset (session 38): `pacact train` with the zoo cpu section as committed plus
# `-params PARAMS`, from ../c4_4.8e4's BC (runs/c4_48k/act), 2.4·10⁴ chunks, no validation, then the final model on
# the 150 test episodes. The control is ../c4_4.8e4's 2.4·10⁴-chunk checkpoint of the same seed (a 4.8·10⁴ run is a
# 2.4·10⁴ one up to there: constant learning rate, no validation). Resumable (checkpoints every 2,000 chunks).
# Usage: c4_variant.sh RUN_FOLDER LABEL PARAMS SEED...   (the seeds one after another; at most two lanes at once)
# PARAMS: one `-params` value, or several separated by ';' (e.g. "beta1:1.1;policy_kwargs:dict(...)").
# N_CHUNKS (environment, default 24000): the chunk steps to train to; a run folder holding an earlier checkpoint
# resumes from it. BC (environment, default runs/c4_48k/act): the LeRobot checkpoint post-trained.
# Every run here before session 55 trained without a critic warm-up; the zoo section has one since (4,096 chunks), so
# `critic_warmup_steps:0` comes first and PARAMS can set it again (critic_warmup/run.sh: 4096).
set -uo pipefail
cd "$(dirname "$0")/../.."; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=$1; LABEL=$2; IFS=';' read -ra PARAMS <<< "$3"; shift 3; E=SquareAssembly-v0; mkdir -p $D
for S in "$@"; do
  RUN=$D/logs/pac_ppo/${E}_s$S
  if [ ! -e $RUN/final_model.zip ]; then
    t0=$(date +%s)
    .venv/bin/pacact train --algo pac_ppo --env $E -conf zoo_configs/pac_ppo_cpu.yml --pretrained ${BC:-runs/c4_48k/act} \
      -f $D/logs --seed $S -n ${N_CHUNKS:-24000} --eval-freq 0 --save-freq 2000 --no-progress \
      -params critic_warmup_steps:0 "${PARAMS[@]}" \
      >> $D/train_s$S.log 2>&1
    echo "WALL train_s$S $(( $(date +%s) - t0 )) s" >> $D/wall.txt
  fi
  if [ -e $RUN/final_model.zip ] && [ ! -e $D/eval_final_s$S.json ]; then
    t0=$(date +%s)
    .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$RUN/final_model.zip', 'PAC-ACT $LABEL s$S final', '$E', [22, 32, 42], 50, None))
open('$D/eval_final_s$S.json.tmp', 'w').write(json.dumps(r))" >> $D/eval.log 2>&1 && mv $D/eval_final_s$S.json.tmp $D/eval_final_s$S.json
    echo "WALL eval_final_s$S $(( $(date +%s) - t0 )) s" >> $D/wall.txt
  fi
done
echo DONE "$@"
