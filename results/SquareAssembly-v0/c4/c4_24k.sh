#!/usr/bin/env bash
# s34: the c = 4 runs of s33 (runs/s33/c4, 1.2e4 chunks from the 12,000-step BC) continued from their 12,000-chunk
# checkpoints to 2.4e4 chunks (9.6e4 control steps, ~510 episodes), in a copy of their run folders; then the final
# model on the 150 test episodes. Usage: c4_24k.sh SEED. Resumable (checkpoints every 2,000 chunks).
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/s34/c4_24k; S=$1
RUN=$D/logs/pac_ppo/SquareAssembly-v0_s$S; FROM=runs/s33/c4/logs/pac_ppo/SquareAssembly-v0_s$S
if [ ! -d $RUN ]; then
  mkdir -p $RUN/checkpoints
  cp -r $FROM/config.yml $FROM/tb $RUN/ && cp $FROM/checkpoints/rl_model_12000_steps.zip $RUN/checkpoints/
fi
if [ ! -e $RUN/final_model.zip ]; then
  t0=$(date +%s)
  .venv/bin/pacact train --algo pac_ppo --env SquareAssembly-v0 -conf zoo_configs/pac_ppo_cpu.yml \
    --pretrained runs/s31/bc600_12k -f $D/logs --seed $S -n 24000 --eval-freq 0 --save-freq 2000 --no-progress \
    -params "env_wrapper:[{'pacact_sb3.ChunkStepWrapper': {'n_action_steps': 4}}]" >> $D/train_s$S.log 2>&1
  echo "WALL train_s$S $(( $(date +%s) - t0 )) s" >> $D/timings.txt
fi
if [ ! -e $D/eval_s$S.json ]; then
  t0=$(date +%s)
  .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$RUN/final_model.zip', 'PAC-ACT c=4 2.4e4 s$S final', 'SquareAssembly-v0', [22, 32, 42], 50, None))
json.dump(r, open('$D/eval_s$S.json', 'w'))
print('success', sum(e['success'] for e in r['episodes']) / len(r['episodes']))" >> $D/test_s$S.log 2>&1
  echo "WALL test_s$S $(( $(date +%s) - t0 )) s" >> $D/timings.txt
fi
echo DONE $S
