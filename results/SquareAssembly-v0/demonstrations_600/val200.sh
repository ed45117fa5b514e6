#!/usr/bin/env bash
# s30: after lane b, the 200-demonstration BC (runs/s29/bc_cos_s0) on the same 30 validation episodes.
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
until grep -q "DONE b" runs/s30/rl_b.log; do sleep 15; done
s=$(date +%s)
.venv/bin/pacact eval --env SquareAssembly-v0 --policy runs/s29/bc_cos_s0 --episodes 30 --seeds 1000 --out runs/s30/val_bc200 > runs/s30/val_bc200.log 2>&1
echo "WALL val_bc200 $(( $(date +%s) - s )) s" >> runs/s30/timings.txt
