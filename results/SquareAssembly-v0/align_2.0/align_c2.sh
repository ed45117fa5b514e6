#!/usr/bin/env bash
# s34: PAC-ACT at c = 2 (the zoo section as committed) with the shaped reward's alignment potential on
# (reward_config align_coef 2.0: the nut's offset from the peg axis and its yaw error, telescoping), all else as
# committed, from the 12,000-step BC, 2.4e4 chunks; control: runs/s32/c2 (same seeds). Then the final model on the
# 150 test episodes. Usage: align_c2.sh SEED. Resumable (checkpoints every 2,000 chunks).
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/s34/align2; mkdir -p $D; S=$1
RUN=$D/logs/pac_ppo/SquareAssembly-v0_s$S
if [ ! -e $RUN/final_model.zip ]; then
  t0=$(date +%s)
  .venv/bin/pacact train --algo pac_ppo --env SquareAssembly-v0 -conf zoo_configs/pac_ppo_cpu.yml \
    --pretrained runs/s31/bc600_12k -f $D/logs --seed $S -n 24000 --eval-freq 0 --save-freq 2000 --no-progress \
    -params "env_kwargs:{'cameras': [], 'environment_state': True, 'handle_state': True, 'max_episode_steps': 256, 'reward_mode': 'shaped', 'reward_config': {'align_coef': 2.0}}" \
    >> $D/train_s$S.log 2>&1
  echo "WALL train_s$S $(( $(date +%s) - t0 )) s" >> $D/timings.txt
fi
if [ ! -e $D/eval_s$S.json ]; then
  t0=$(date +%s)
  .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$RUN/final_model.zip', 'PAC-ACT c=2 align 2.0 s$S final', 'SquareAssembly-v0', [22, 32, 42], 50, None))
json.dump(r, open('$D/eval_s$S.json', 'w'))
print('success', sum(e['success'] for e in r['episodes']) / len(r['episodes']))" >> $D/test_s$S.log 2>&1
  echo "WALL test_s$S $(( $(date +%s) - t0 )) s" >> $D/timings.txt
fi
echo DONE $S
