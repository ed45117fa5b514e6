#!/bin/bash
# Diagnosis: the by-hand Contour DP (3,000 steps, then resumed to 9,000) vs reproduce's one-go 9,000.
set -e
cd /work/main
export OMP_NUM_THREADS=1
D=runs/reproduce_cpu/tasks/MetalTouch-Contour-v0/dataset
O=runs/s41/dp_contour
.venv/bin/pacact pretrain --policy diffusion --preset cpu --dataset $D --out $O --steps 3000
cp -r $O runs/s41/dp_contour_3000
.venv/bin/pacact pretrain --policy diffusion --preset cpu --dataset $D --out $O --steps 9000 --resume --overwrite
echo done
