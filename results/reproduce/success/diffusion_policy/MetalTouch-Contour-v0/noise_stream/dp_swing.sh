#!/bin/bash
# Contour DP, cpu preset (constant lr 1e-4): validation success of the final model and of the same run continued
# 500 and 1,000 steps (resume is exact since 7314715), for the one-go reproduce run (12.0% test) and the
# 3,000-then-resumed run (90.0% test). 50 validation episodes (reset seeds 1000*10^4 + i), never test episodes.
cd /work/main
export OMP_NUM_THREADS=1
while ! grep -q "pretrain Diffusion Policy MetalTouch-Cross-v0" runs/s41/reproduce_success.log; do sleep 30; done
D=runs/reproduce_cpu/tasks/MetalTouch-Contour-v0/dataset
ev() { .venv/bin/pacact eval --env MetalTouch-Contour-v0 --policy $1 --episodes 50 --seeds 1000 --out runs/s41/swing_eval/$(basename $1); }
for base in oneshot resumed; do
  if [ $base = oneshot ]; then src=runs/reproduce_cpu/tasks/MetalTouch-Contour-v0/diffusion; else src=runs/s41/dp_contour; fi
  W=runs/s41/swing_$base
  rm -rf $W $W.training && cp -r $src $W && mkdir -p $W.training && cp -r $src.training/checkpoints $W.training/
  cp -r $W ${W}_9000
  ev ${W}_9000
  for S in 9500 10000; do
    .venv/bin/pacact pretrain --policy diffusion --dataset $D --out $W --steps $S --resume --overwrite
    cp -r $W ${W}_$S
    ev ${W}_$S
  done
done
echo done
