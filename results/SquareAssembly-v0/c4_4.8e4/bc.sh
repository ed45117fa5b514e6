#!/usr/bin/env bash
# Session 37: the rebuilt BC (runs/c4_48k/act) on the 150 test episodes, as LeRobot runs it (`bc.sh 10`: its
# c0 = 10 -> eval_bc.json) or executing c actions per chunk (`bc.sh 4`: a copy act_c4 with n_action_steps 4, the
# policy PAC-ACT at c = 4 starts from -> eval_bc_c4.json), with ../evaluate_bc.sh.
set -uo pipefail
cd "$(dirname "$0")/../../.."
D=runs/c4_48k; C=$1
if [ "$C" = 10 ]; then OUT=$D/eval_bc.json; NAME="ACT (BC)"
else OUT=$D/eval_bc_c$C.json; NAME="ACT (BC) n_action_steps $C"
fi
bash results/SquareAssembly-v0/evaluate_bc.sh $D/act $C $OUT "$NAME"
