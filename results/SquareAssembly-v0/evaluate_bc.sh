#!/usr/bin/env bash
# A BC checkpoint run by LeRobot (LeRobotACTRunner, select_action), deterministic, limit 500, on SEEDS x EPISODES
# Square test (or validation) episodes, executing C actions per chunk: C = 10 the checkpoint as it is (its c0);
# another C a copy ACT_cC made by `pacact export --n-action-steps C` (same weights and processors). The result
# (EvaluationResult.to_dict()) goes to OUT, its wall time to OUT's folder's wall.txt as "WALL <OUT's stem> N s".
# Usage: evaluate_bc.sh ACT C OUT NAME [SEEDS] [EPISODES]   (SEEDS a Python list, default "[22, 32, 42]"; 50)
# Skips an OUT already there. Used by bc_levers/run.sh, c4_4.8e4/bc.sh and demo_c4/bc_c4.sh.
set -uo pipefail
cd "$(dirname "$0")/../.."; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
ACT=$1; C=$2; OUT=$3; NAME=$4; SEEDS=${5:-"[22, 32, 42]"}; EPISODES=${6:-50}
[ -e "$OUT" ] && exit 0
CKPT=$ACT
if [ "$C" != 10 ]; then
  CKPT=${ACT}_c$C
  [ -e "$CKPT" ] || .venv/bin/pacact export --model "$ACT" --out "$CKPT" --n-action-steps "$C" || exit 1
fi
t0=$(date +%s)
.venv/bin/python - <<PY || exit 1
import json, torch
torch.set_num_threads(1)
from pacact_sb3.evaluation.rollout import evaluate
from pacact_sb3.evaluation.runners import LeRobotACTRunner
r = evaluate(LeRobotACTRunner("$CKPT", name="$NAME"), "SquareAssembly-v0", seeds=$SEEDS, episodes=$EPISODES,
             progress=False)
open("$OUT.tmp", "w").write(json.dumps(r.to_dict()))
PY
mv "$OUT.tmp" "$OUT" && echo "WALL $(basename "$OUT" .json) $(( $(date +%s) - t0 )) s" >> "$(dirname "$OUT")/wall.txt"
