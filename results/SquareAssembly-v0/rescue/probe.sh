#!/usr/bin/env bash
# s29: after the BC: its test evaluation (lane 1) and the rescue probes (lane 2)
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
BC=runs/s29/bc_cos_s0
until grep -q "WALL pretrain" runs/s29/bc.log; do sleep 15; done
(
  s=$(date +%s)
  .venv/bin/python - <<PY
import json, torch
torch.set_num_threads(1)
from pacact_sb3.evaluation.rollout import evaluate
from pacact_sb3.evaluation.runners import LeRobotACTRunner
r = evaluate(LeRobotACTRunner("$BC", name="ACT (BC)"), "SquareAssembly-v0", seeds=[22, 32, 42], episodes=50, progress=False)
open("runs/s29/eval_bc.json", "w").write(json.dumps(r.to_dict()))
print("BC test success", r.to_dict().get("success_rate"))
PY
  echo "WALL eval_bc $(( $(date +%s) - s ))"
  s=$(date +%s)
  .venv/bin/python benchmarks/noise_scale.py --checkpoint $BC --env SquareAssembly-v0 --episodes 30 --n-action-steps 8 \
    --log-std -2.5 --spaces normalized --noise-correlation 0.9 --samples 8 --dim-log-std 6=-0.5 \
    --env-kwargs '{"reward_mode": "shaped", "max_episode_steps": 256}' --json runs/s29/rescue_grip-0.5.json
  echo "WALL grip-0.5 $(( $(date +%s) - s ))"
) > runs/s29/lane1.log 2>&1 &
(
  s=$(date +%s)
  .venv/bin/python benchmarks/noise_scale.py --checkpoint $BC --env SquareAssembly-v0 --episodes 30 --n-action-steps 8 \
    --log-std -2.5 --spaces normalized --noise-correlation 0.9 --samples 8 \
    --env-kwargs '{"reward_mode": "shaped", "max_episode_steps": 256}' --json runs/s29/rescue_train.json
  echo "WALL train_noise $(( $(date +%s) - s ))"
) > runs/s29/lane2.log 2>&1 &
wait
