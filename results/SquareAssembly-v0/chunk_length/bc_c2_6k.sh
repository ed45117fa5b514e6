#!/usr/bin/env bash
# s32: does executing 2 actions per chunk help the 6,000-step Square BCs too (not only the 12,000-step one)? The
# 600-demonstration BCs of runs/s30/bc600 (seed 0, 43.3% at c0 = 10) and runs/s31/bc600_s1 (seed 1, 56.0%), copied
# with n_action_steps 2 in config.json, on the 150 test episodes.
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
R=runs/s32; mkdir -p $R/c_sweep
for pair in "bc600_6k_s0:runs/s30/bc600" "bc600_6k_s1:runs/s31/bc600_s1"; do
  v=${pair%%:*}; src=${pair#*:}; out=$R/eval_${v}_c2.json
  [ -e $out ] && continue
  rm -rf $R/c_sweep/${v}_c2; cp -r $src $R/c_sweep/${v}_c2
  s=$(date +%s)
  .venv/bin/python - <<PY
import json, torch
torch.set_num_threads(1)
path = "$R/c_sweep/${v}_c2/config.json"
config = json.load(open(path)); config["n_action_steps"] = 2; json.dump(config, open(path, "w"), indent=4)
from pacact_sb3.evaluation.rollout import evaluate
from pacact_sb3.evaluation.runners import LeRobotACTRunner
r = evaluate(LeRobotACTRunner("$R/c_sweep/${v}_c2", name="ACT (BC) $v n_action_steps 2"), "SquareAssembly-v0", seeds=[22, 32, 42], episodes=50, progress=False)
open("$out.tmp", "w").write(json.dumps(r.to_dict()))
PY
  mv $out.tmp $out && echo "WALL test_${v}_c2 $(( $(date +%s) - s )) s" >> $R/timings.txt
done
echo DONE bc_c2_6k
