#!/bin/bash
# after dp_resume2: test episodes of the resumed 9,000-step DP
cd /work/main
export OMP_NUM_THREADS=1
while ! grep -q "^done" runs/s41/dp_resume2.log; do sleep 20; done
.venv/bin/pacact eval --env MetalTouch-Contour-v0 --policy runs/s41/dp_contour --episodes 50 --seeds 22 32 42 --out runs/s41/eval_dp_contour
echo done
