#!/usr/bin/env bash
# s30: the 400 demonstrations after runs/dp/Square/dataset's 200 (reset seeds 0..199), two collections at once
# (695 s each). bc.sh then merges them (LeRobot's lerobot-edit-dataset) into the 400- and 600-demonstration datasets.
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
for S in 200 400; do
  nohup bash -c "S=\$(date +%s); .venv/bin/pacact collect --env SquareAssembly-v0 --episodes 200 --seed $S --root runs/s30/ds_$S --cameras --environment-state --handle-state; echo collect_$S \$(( \$(date +%s) - S )) s >> runs/s30/timings.txt" > runs/s30/collect_$S.log 2>&1 &
done
