#!/bin/bash
# seed 0 running (resumed); then: validate it, train seed 1, validate it
cd /work/main
export OMP_NUM_THREADS=1
S=results/reproduce/success/diffusion_policy/MetalTouch-Contour-v0/noise_stream/dp_cosine.py
while pgrep -f "dp_cosine.py runs/s41/dp_cosine" > /dev/null; do sleep 20; done
date; .venv/bin/pacact eval --env MetalTouch-Contour-v0 --policy runs/s41/dp_cosine --episodes 50 --seeds 1000 --out runs/s42/val_cosine_s0
date; .venv/bin/python $S runs/s42/dp_cosine_s1 1
date; .venv/bin/pacact eval --env MetalTouch-Contour-v0 --policy runs/s42/dp_cosine_s1 --episodes 50 --seeds 1000 --out runs/s42/val_cosine_s1
date; echo done
