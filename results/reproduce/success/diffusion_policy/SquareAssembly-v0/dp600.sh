#!/usr/bin/env bash
# s34: LeRobot's Diffusion Policy (the cpu preset, 9,000 steps) on Square's 600-demonstration dataset, the one the
# current Square BC (runs/s31/bc600_12k, 63.3%) and pacact demo (runs/demo_square_c2) trained on; then pacact eval
# on the 150 test episodes (50 x seeds 22 / 32 / 42), for success.json's Square column. Resumable.
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/s34/dp600; mkdir -p $D
if [ ! -e $D/diffusion/model.safetensors ]; then
  t0=$(date +%s)
  .venv/bin/pacact pretrain --policy diffusion --preset cpu --dataset runs/demo_square_c2/dataset --out $D/diffusion \
    --resume >> $D/pretrain.log 2>&1
  echo "WALL pretrain $(( $(date +%s) - t0 )) s" >> $D/timings.txt
fi
if [ ! -e $D/eval_dp/results.json ]; then
  t0=$(date +%s)
  .venv/bin/pacact eval --env SquareAssembly-v0 --policy $D/diffusion --episodes 50 --seeds 22 32 42 \
    --out $D/eval_dp >> $D/eval.log 2>&1
  echo "WALL eval $(( $(date +%s) - t0 )) s" >> $D/timings.txt
fi
echo DONE dp600
