#!/usr/bin/env bash
# Session 39, no training: how many actions of each chunk the deployed PAC-ACT executes before it replans.
# The c = 4 preset's models (../c4_4.8e4's 2.4·10⁴-chunk checkpoints, the zoo preset's budget) exported to LeRobot
# checkpoints, run by LeRobot with n_action_steps 4 (as trained, `c4`), 2 (`c2`), 1 (`c1`), or 1 with temporal
# ensembling (`te`, coefficient 0.01, LeRobot's ACT default for it). Stage `validate`: 60 validation episodes (reset
# seeds 1000·10⁴ + i, never a test episode) per variant and seed, to choose. Stage `test VARIANT`: the chosen variant
# of the models on the 150 test episodes; `test-final`: the same for the 4.8·10⁴-chunk final models; `test-bc`: the
# BC (runs/c4_48k/act) run the same way. Resumable: each evaluation writes its JSON once.
# Usage: run.sh validate SEED...  |  run.sh test VARIANT SEED...  |  run.sh test-final VARIANT SEED...
#        |  run.sh test-bc VARIANT
# Other models (session 45, ../beta1_0_execution_horizon/run.sh): EXEC_DIR (output folder), RUNS_24K and RUNS_48K
# (the pac_ppo log folders whose seeds' 2.4·10⁴-chunk checkpoints and 4.8·10⁴-chunk final models are exported),
# VARIANTS (those `validate` runs); by default the c = 4 preset's as above.
set -uo pipefail
cd "$(dirname "$0")/../../.."; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=${EXEC_DIR:-runs/s39/exec}; E=SquareAssembly-v0; mkdir -p $D

variant() {  # variant SOURCE_CKPT VARIANT -> a LeRobot checkpoint folder running SOURCE with VARIANT's execution
  local out=$D/$(basename $1)_$2
  [ -e $out/config.json ] && { echo $out; return; }
  cp -r $1 $out.tmp && .venv/bin/python -c "
import json; p = '$out.tmp/config.json'; c = json.load(open(p))
c['n_action_steps'], c['temporal_ensemble_coeff'] = {'c4': (4, None), 'c2': (2, None), 'c1': (1, None),
                                                     'te': (1, 0.01)}['$2']
json.dump(c, open(p, 'w'), indent=4)" && mv $out.tmp $out && echo $out
}

evaluate() {  # evaluate CKPT NAME SEEDS EPISODES OUT_JSON
  [ -e $5 ] && return
  local t0=$(date +%s)
  .venv/bin/python -c "
import json, torch
torch.set_num_threads(1)
from pacact_sb3.evaluation.rollout import evaluate
from pacact_sb3.evaluation.runners import LeRobotACTRunner
r = evaluate(LeRobotACTRunner('$1', name='$2'), '$E', seeds=[$3], episodes=$4, progress=False)
open('$5.tmp', 'w').write(json.dumps(r.to_dict()))" >> $D/eval.log 2>&1 && mv $5.tmp $5
  echo "WALL $(basename $5 .json) $(( $(date +%s) - t0 )) s" >> $D/wall.txt
}

exported() {  # exported SEED [48k] -> the seed's 2.4·10⁴-chunk checkpoint (48k: its final model) as a LeRobot checkpoint
  local out=$D/pacact_s${2:-}$1 zip=${RUNS_24K:-runs/c4_48k/logs/pac_ppo}/${E}_s$1/checkpoints/rl_model_24000_steps.zip
  [ "${2:-}" = 48k ] && zip=${RUNS_48K:-runs/c4_48k/logs/pac_ppo}/${E}_s$1/final_model.zip
  [ -e $out/config.json ] || .venv/bin/pacact export --model $zip --out $out >> $D/export.log 2>&1
  echo $out
}

case $1 in
  validate) shift
    for S in "$@"; do for V in ${VARIANTS:-c4 c2 te}; do
      evaluate $(variant $(exported $S) $V) "PAC-ACT s$S $V" 1000 60 $D/val_s${S}_$V.json
    done; done ;;
  test) V=$2; shift 2
    for S in "$@"; do evaluate $(variant $(exported $S) $V) "PAC-ACT s$S $V" "22, 32, 42" 50 $D/test_s${S}_$V.json; done ;;
  test-final) V=$2; shift 2
    for S in "$@"; do
      evaluate $(variant $(exported $S 48k) $V) "PAC-ACT s48k$S $V" "22, 32, 42" 50 $D/test_s48k${S}_$V.json
    done ;;
  test-bc)
    evaluate $(variant runs/c4_48k/act $2) "ACT (BC) $2" "22, 32, 42" 50 $D/test_bc_$2.json ;;
esac
echo DONE "$@"
