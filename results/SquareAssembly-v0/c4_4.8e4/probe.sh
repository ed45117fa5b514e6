#!/usr/bin/env bash
# Session 37: the rescue probe of ../rescue/c4/probe_c4.sh on this run's seed-22 final model (4.8·10⁴ chunks,
# exported): 20 probe start states (reset seeds 555e4 + i) x 8 sampled rollouts, the zoo section's noise, c = 4,
# 256-step episodes, shaped reward. Does twice the training leave the noise anything to find?
set -uo pipefail
cd "$(dirname "$0")/../../.."; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/c4_48k; C=$D/act_pacact_s22
[ -e $C ] || .venv/bin/pacact export --model $D/logs/pac_ppo/SquareAssembly-v0_s22/final_model.zip --out $C
t0=$(date +%s)
.venv/bin/python benchmarks/noise_scale.py --checkpoint $C --env SquareAssembly-v0 --episodes 20 --n-action-steps 4 \
  --log-std -2.5 --spaces normalized --noise-correlation 0.9 --samples 8 \
  --env-kwargs '{"reward_mode": "shaped", "max_episode_steps": 256}' --json $D/rescue_s22.json > $D/rescue_s22.txt 2>&1
echo "WALL rescue_s22 $(( $(date +%s) - t0 )) s" >> $D/wall.txt
