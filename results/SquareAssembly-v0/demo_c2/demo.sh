#!/usr/bin/env bash
# Sessions 32-33 (runs/demo_square_c2): `pacact demo` for Square at the zoo section's c = 2, its first stages
# pre-seeded by hand (as Square5 did): the dataset (runs/s30/dataset600: 600 demonstrations, LeRobot's merge of three
# 200-episode collections, demonstrations_600/ here), the BC (runs/s31/bc600_12k: square_cpu at 12,000 steps, what the
# preset is now, bc600_12k/ here) and its test evaluation (runs/s31/eval_bc600_12k.json, the same 150 episodes); then
# the PAC-ACT seeds two at a time with validation, as `pacact demo` trains them; then `pacact demo`, which skips
# what exists and runs export, test evaluation and report. Lane $1: a (22 then 42) | b (32) | demo (waits for the
# three seeds). Resumable: rerun the same lanes (seeds 22 and 32 were resumed, from 10,000 and 2,000 chunks).
# Since session 36 the zoo section executes c = 4: to rerun this at c = 2, add to pacact train
#   -params "env_wrapper:[{'pacact_sb3.ChunkStepWrapper': {'n_action_steps': 2}}]"
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/demo_square_c2; mkdir -p $D
[ -e $D/dataset ] || cp -r runs/s30/dataset600 $D/dataset
[ -e $D/act ] || cp -r runs/s31/bc600_12k $D/act
[ -e $D/eval_bc.json ] || cp runs/s31/eval_bc600_12k.json $D/eval_bc.json
train() {
  [ -e $D/logs/pac_ppo/SquareAssembly-v0_s$1/final_model.zip ] && return
  .venv/bin/pacact train --algo pac_ppo --env SquareAssembly-v0 -conf zoo_configs/pac_ppo_cpu.yml --pretrained $D/act \
    -f $D/logs --seed $1 -n 24000 --eval-freq 3000 --eval-episodes 30 --save-freq 2000 --no-progress >> $D/train_s$1.log 2>&1
}
case $1 in
  a) train 22; train 42 ;;
  b) train 32 ;;
  demo) until [ -e $D/logs/pac_ppo/SquareAssembly-v0_s42/final_model.zip ] && \
              [ -e $D/logs/pac_ppo/SquareAssembly-v0_s32/final_model.zip ]; do sleep 30; done
        .venv/bin/pacact demo --env SquareAssembly-v0 --out $D --demonstrations 600 --pretrain-preset square_cpu \
          --pretrain-steps 12000 --timesteps 24000 --validation-freq 3000 --validation-episodes 30 >> $D/demo.log 2>&1 ;;
esac
echo DONE $1
