#!/bin/bash
set -e
cd /work/main
export OMP_NUM_THREADS=1
.venv/bin/pacact pretrain --policy diffusion --preset cpu --dataset runs/reproduce_cpu/tasks/MetalTouch-Contour-v0/dataset --out runs/s41/dp_contour --steps 9000 --resume
echo done
