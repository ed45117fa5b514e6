#!/usr/bin/env bash
# s34: how often does the training noise rescue the deterministic policy's failures at c = 2? The 12,000-step BC
# and the demo's seed-22 final model (exported), 20 probe start states (reset seeds 555e4 + i) x 8 sampled rollouts,
# the zoo section's noise, 256-step episodes, shaped reward. Usage: probe_c2.sh bc|s22
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/s34/rescue; W=$1
case $W in bc) C=runs/s31/bc600_12k ;; s22) C=runs/demo_square_c2/act_pacact_s22 ;; esac
t0=$(date +%s)
.venv/bin/python benchmarks/noise_scale.py --checkpoint $C --env SquareAssembly-v0 --episodes 20 --n-action-steps 2 \
  --log-std -2.5 --spaces normalized --noise-correlation 0.9 --samples 8 \
  --env-kwargs '{"reward_mode": "shaped", "max_episode_steps": 256}' --json $D/rescue_$W.json > $D/rescue_$W.txt 2>&1
echo "WALL rescue_$W $(( $(date +%s) - t0 )) s" >> $D/timings.txt
