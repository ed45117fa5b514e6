#!/usr/bin/env bash
# s35: the c = 2 rescue probe (../c2/probe_c2.sh) at the zoo section's c = 4: how often does the training noise beat
# the mean chunk on the same start state? The session-35 demo's BC (runs/demo_square_c4/act, 12,000 steps) or its
# seed-22 final model (exported), 20 probe start states (reset seeds 555e4 + i) x 8 sampled rollouts, the zoo
# section's noise, 256-step episodes, shaped reward. Usage: probe_c4.sh bc|s22
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/s35/rescue_c4; W=$1; mkdir -p $D
case $W in bc) C=runs/demo_square_c4/act ;; s22) C=runs/demo_square_c4/act_pacact_s22 ;; esac
t0=$(date +%s)
.venv/bin/python benchmarks/noise_scale.py --checkpoint $C --env SquareAssembly-v0 --episodes 20 --n-action-steps 4 \
  --log-std -2.5 --spaces normalized --noise-correlation 0.9 --samples 8 \
  --env-kwargs '{"reward_mode": "shaped", "max_episode_steps": 256}' --json $D/rescue_$W.json > $D/rescue_$W.txt 2>&1
echo "WALL rescue_$W $(( $(date +%s) - t0 )) s" >> $D/timings.txt
