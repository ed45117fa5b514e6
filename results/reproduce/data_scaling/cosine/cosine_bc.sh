#!/usr/bin/env bash
# Cross (and Diamond n400) BC, cosine learning-rate decay vs the constant rate of cpu_k20 (the data-scaling runs' pretraining), one
# change: the same datasets (runs/reproduce/cpu_cross n400, n800; runs/reproduce/cpu Diamond n400), preset, steps (2,500) and training seeds 0 and 1;
# the rate decays 1e-4 -> 1e-6 along a cosine (LeRobot's cosine_decay_with_warmup, no warm-up). Then the 150 test
# episodes as data_scaling evaluates them. Two lanes (one per training seed), each started when a lane of Square6's
# post-processing is free. Lane 0 also probes Square's exploration noise on its BC (benchmarks/noise_scale.py). Rerun to resume (pretrain resumes; finished stages are skipped).
set -uo pipefail
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
R=runs/s28/cross_cos
mkdir -p $R
one() {  # task n seed
  local D=runs/reproduce/$4/data_scaling/MetalTouch-$1-v0 out=$R/$1_n$2_s$3 ev=$R/eval_$1_n$2_s$3.json s=$(date +%s)
  [ -e $out/model.safetensors ] || .venv/bin/python -c "
from dataclasses import replace
from pacact_sb3.pretrain import PRESETS, pretrain
p = replace(PRESETS['cpu_k20'], scheduler={'type': 'cosine_decay_with_warmup', 'num_warmup_steps': 0,
            'num_decay_steps': 2500, 'peak_lr': 1e-4, 'decay_lr': 1e-6})
pretrain('$D/n$2/dataset', '$out', preset=p, seed=$3, resume=True, progress=False)
"
  echo "WALL pretrain $1 n$2 s$3 $(( $(date +%s) - s ))"; s=$(date +%s)
  [ -e $ev ] || .venv/bin/python -c "
import json
from pacact_sb3.evaluation.rollout import evaluate
from pacact_sb3.evaluation.runners import LeRobotACTRunner
r = evaluate(LeRobotACTRunner('$out', name='ACT cosine n=$2 s$3'), 'MetalTouch-$1-v0', seeds=[22, 32, 42],
             episodes=50, max_steps=None, progress=False)
open('$ev.tmp', 'w').write(json.dumps(r.to_dict()))
" && mv $ev.tmp $ev
  echo "WALL eval $1 n$2 s$3 $(( $(date +%s) - s ))"
}
noise() {  # Square: what sampling does to the BC that PAC-ACT starts from (no training; reset seeds 555·10⁴ + i)
  local out=runs/s28/noise_square_bc.json s=$(date +%s)
  [ -e $out ] || .venv/bin/python benchmarks/noise_scale.py --checkpoint runs/s27/bc_cos_s0 --env SquareAssembly-v0 \
    --episodes 30 --n-action-steps 8 --log-std -2.5 -2.0 -1.5 --spaces normalized --noise-correlation 0.9 \
    --env-kwargs '{"reward_mode": "shaped", "max_episode_steps": 256}' --json $out.tmp > runs/s28/noise_square_bc.txt 2>&1 \
    && mv $out.tmp $out
  echo "WALL noise $(( $(date +%s) - s ))"
}
( until grep -q "WALL eval_final_s42" runs/exp/Square6/post1.log 2>/dev/null && [ "$(grep -c WALL runs/exp/Square6/post2.log)" -ge 4 ]; do sleep 20; done
  one Cross 800 0 cpu_cross; one Cross 400 0 cpu_cross; noise; one Diamond 400 1 cpu ) > $R/lane0.log 2>&1 &
( until grep -q "^DONE" runs/s28_post6.log 2>/dev/null; do sleep 20; done
  one Cross 800 1 cpu_cross; one Cross 400 1 cpu_cross; one Diamond 400 0 cpu ) > $R/lane1.log 2>&1 &
wait
echo DONE
