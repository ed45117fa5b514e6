#!/usr/bin/env bash
# s32: how closed-loop must the Square BC be? The 12,000-step 600-demonstration BC (runs/s31/bc600_12k: K = 20,
# trained and run with c0 = 10; validation 46.7% on 30 episodes, seed 1000) run by LeRobot with n_action_steps
# 1, 2, 4, 8 (a copy of the checkpoint with config.json edited) and with LeRobot's temporal ensembling
# (n_action_steps 1, temporal_ensemble_coeff 0.01, ACT's value). The same 30 validation episodes each.
set -uo pipefail
cd /work/main; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
R=runs/s32; C=$R/c_sweep; mkdir -p $C
for v in c8 c4 c2 c1 te; do
  [ -e $C/val_$v/results.json ] && continue
  rm -rf $C/$v; cp -r runs/s31/bc600_12k $C/$v
  .venv/bin/python - <<PY
import json
path = "$C/$v/config.json"
config = json.load(open(path))
config.update({"n_action_steps": 1, "temporal_ensemble_coeff": 0.01} if "$v" == "te" else {"n_action_steps": int("$v"[1:])})
json.dump(config, open(path, "w"), indent=4)
PY
  s=$(date +%s)
  .venv/bin/pacact eval --env SquareAssembly-v0 --policy $C/$v --episodes 30 --seeds 1000 --out $C/val_$v > $C/val_$v.log 2>&1
  echo "WALL val_$v $(( $(date +%s) - s )) s" >> $R/timings.txt
done
echo DONE csweep
