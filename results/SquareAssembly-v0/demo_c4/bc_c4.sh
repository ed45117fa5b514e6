#!/usr/bin/env bash
# s35: the demo's BC (runs/demo_square_c4/act) run by LeRobot with n_action_steps 4 (a copy act_c4 with it in
# config.json): the policy PAC-ACT at c = 4 starts from, on the same 150 test episodes (../evaluate_bc.sh).
set -uo pipefail
cd "$(dirname "$0")/../../.."
D=runs/demo_square_c4
bash results/SquareAssembly-v0/evaluate_bc.sh $D/act 4 $D/eval_bc_c4.json "ACT (BC) n_action_steps 4"
