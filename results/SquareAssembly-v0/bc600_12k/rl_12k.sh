#!/usr/bin/env bash
# s31: PAC-ACT from the 600-demonstration BC pretrained 12,000 steps (runs/s31/bc600_12k: square_cpu with steps and
# cosine over 12,000, training seed 0), chosen on validation: 46.7% (14/30) against 36.7% for the 6,000-step BCs of
# seeds 0 and 1. pac_ppo_cpu.yml unchanged, 1.2e4 chunks (as session 30's runs from the 6,000-step BC: 63.3 / 55.3 /
# 56.7%), final models on the 150 test episodes. Lane $1 = training seed (22 | 32 | 42). (A first start of this script
# from the seed-1 BC was stopped after 6 min, when the 12,000-step BC's evaluations came in.)
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
S=$1; R=runs/s31/bc12k; BC=runs/s31/bc600_12k; L=$R/logs/pac_ppo/SquareAssembly-v0; mkdir -p $R
wall() { echo "WALL $1 $(( $(date +%s) - $2 )) s" >> $R/timings.txt; }
s=$(date +%s)
[ -e ${L}_s$S/final_model.zip ] || .venv/bin/pacact train --algo pac_ppo --env SquareAssembly-v0 \
  -conf zoo_configs/pac_ppo_cpu.yml --pretrained $BC -f $R/logs --seed $S -n 12000 --eval-freq 0 --save-freq 2000 \
  --no-progress > $R/train_s$S.log 2>&1
wall train_s$S $s; s=$(date +%s)
out=$R/eval_s$S.json
[ -e $out ] || .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('${L}_s$S/final_model.zip', 'PAC-ACT (BC 12k) s$S final', 'SquareAssembly-v0', [22, 32, 42], 50, None))
open('$out.tmp', 'w').write(json.dumps(r))
" && mv $out.tmp $out
wall test_s$S $s
echo DONE $S
