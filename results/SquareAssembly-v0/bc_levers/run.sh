#!/usr/bin/env bash
# Session 46: two BC-side levers on the preset's data (README "Next, untried": the ceiling at ~81-84% is shared by
# every c = 4 RL variant since session 35). One change each against the preset's BC (square_cpu, 12,000 steps,
# cosine 1e-4 -> 1e-6, training seed 0, on the demo's 600 demonstrations: 60.0% at c0 = 10, 76.0% at c = 4):
#   24k:  24,000 steps, the cosine over 24,000 (8.3 passes over the 92,578 frames instead of 4.1);
#   cvae: LeRobot's CVAE on (use_vae True, its default KL weight 10; PAC-ACT and LeRobot's inference use z = 0);
#   36k:  (session 47, after 24k had improved the BC at every execution) 36,000 steps, the cosine over 36,000.
# The data: `pacact demo ... --until collect` into runs/s46 (record_dataset seed 0, as the demo; the preset's
# 600 demonstrations). Usage: run.sh VARIANT [SEED] (train, then evaluate), two variants at a time. SEED (default
# 0) the pretraining seed; a seed given is in the files' names, VARIANT_sSEED (session 48: 24k seed 1, the BC's
# spread; session 52: `run.sh 24k 0`, the preset's own seed rebuilt beside session 46's bc_24k).
# RUNS (environment, default runs/s46): where the BC, its evaluations and wall.txt go; the data stays runs/s46's
# (session 55: RUNS=runs/s55 run.sh 24k 1, seed 1 rebuilt a third time beside sessions 49 and 50's builds). Its
# prediction, written before it ran: on this AVX-512 machine, whose kernel level rebuilt session 46's seed-0 BC count
# for count (session 54), it gives session 49's seed-1 BC (26 / 30, 105 / 115 / 124 of 150, the same pairs against
# the reference BC), not session 50's (61.3% at c0 = 10; that machine's CPU was not recorded).
# Evaluations (deterministic, limit 500): the 30 validation episodes at c = 4 (reset seeds 1000·10⁴ + i, the
# demo's validation; the preset's BC 19 / 30), then the 150 test episodes at c0 = 10 and at c = 4.
set -uo pipefail
cd "$(dirname "$0")/../../.."; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=${RUNS:-runs/s46}; V=$1; SEED=${2:-0}; N=$V; [ $# -ge 2 ] && N=${V}_s$SEED; M=$D/bc_$N
stamp() { echo "WALL $1 $(( $(date +%s) - $2 )) s" >> $D/wall.txt; }
if [ ! -e $M/model.safetensors ]; then
  t0=$(date +%s)
  .venv/bin/python - <<PY
from dataclasses import replace
from pacact_sb3.pretrain import PRESETS, pretrain
sq = PRESETS["square_cpu"]
variants = {
    "24k": PRESETS["square_cpu_24k"],  # 24,000 steps, the cosine over 24,000 (the preset since session 47)
    "cvae": replace(sq, name="square_cpu_cvae").with_policy(use_vae=True),
    "36k": replace(sq, name="square_cpu_36k", steps=36_000, scheduler={**sq.scheduler, "num_decay_steps": 36_000}),
}
pretrain("runs/s46/dataset", "$M", preset=variants["$V"], resume=True, seed=$SEED, num_threads=1, progress=False,
         log_dir="$D/tb_$N")
PY
  [ -e $M/model.safetensors ] || { echo "pretraining $N failed"; exit 1; }
  stamp pretrain_$N $t0
fi
evaluate() {  # label n_action_steps seeds episodes (../evaluate_bc.sh; the copies at c = 4 / 2: ${M}_c4, ${M}_c2)
  bash results/SquareAssembly-v0/evaluate_bc.sh $M $2 $D/eval_${N}_$1.json "BC $N c$2" "$3" $4
}
evaluate val_c4 4 "[1000]" 30
evaluate test_c10 10 "[22, 32, 42]" 50
evaluate test_c4 4 "[22, 32, 42]" 50
# Added once rl.sh's final models were in: the BC executing 2 actions per chunk (the preset's BC scores 83.3% so).
[ "$V" != cvae ] && evaluate test_c2 2 "[22, 32, 42]" 50
echo DONE $N
