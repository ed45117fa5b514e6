#!/usr/bin/env bash
# Square5's three seeds resumed from their 2.4e4-chunk final models to 4e4 chunks (issue 13, the paper preset's
# Square budget) in runs/exp/Square6, two seeds at a time; rerun the same script to go on (it resumes from the
# newest checkpoint). Then: pacact demo --out runs/exp/Square6 ... --timesteps 40000 (eval_bc.json is Square5's).
set -uo pipefail
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
A=runs/exp/Square5; R=runs/exp/Square6; P=.venv/bin/pacact
mkdir -p $R/logs/pac_ppo
[ -e $R/dataset ] || ln -s ../../dp/Square/dataset $R/dataset
[ -e $R/act ] || cp -r $A/act $R/act
[ -e $R/eval_bc.json ] || cp $A/eval_bc.json $R/eval_bc.json
for S in 22 32 42; do
  d=$R/logs/pac_ppo/SquareAssembly-v0_s$S
  [ -e $d ] || { mkdir -p $d/checkpoints; cp -r $A/logs/pac_ppo/SquareAssembly-v0_s$S/{config.yml,eval,tb,best_model.zip} $d/;
                 cp $A/logs/pac_ppo/SquareAssembly-v0_s$S/final_model.zip $d/checkpoints/rl_model_24064_steps.zip; }
done
train() { $P train --algo pac_ppo --env SquareAssembly-v0 -conf zoo_configs/pac_ppo_cpu.yml --pretrained $R/act \
  -f $R/logs --seed $1 -n 40000 --eval-freq 3000 --eval-episodes 30 --save-freq 2000 --no-progress; }
done_() { [ -e $R/logs/pac_ppo/SquareAssembly-v0_s$1/final_model.zip ]; }
( done_ 22 || train 22; done_ 42 || train 42 ) > $R/lane1.log 2>&1 &
( done_ 32 || train 32 ) > $R/lane2.log 2>&1 &
wait
echo DONE
