#!/usr/bin/env bash
# Session 40, no training: the weight average of the c = 4 recipe's three final models (../c4_4.8e4/, seeds 22 / 32
# / 42 at 4.8·10⁴ chunks, exported to LeRobot in ../execution_horizon/), θ = θ_BC + K · mean_i(θ_i − θ_BC)
# (soup.py), executing 4 actions per chunk as trained. Stage `validate K...`: the three models and each K on 60
# validation episodes (reset seeds 1000·10⁴ + i, never a test episode), to choose. Stage `test K`: K on the 150
# test episodes (50 × seeds 22 / 32 / 42). Resumable: each evaluation writes its folder once.
# Usage: run.sh validate K...  |  run.sh test K
set -euo pipefail
cd "$(dirname "$0")/../../.."; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/s40/soup; E=SquareAssembly-v0; MODELS="runs/s39/exec/pacact_s48k22 runs/s39/exec/pacact_s48k32 runs/s39/exec/pacact_s48k42"
mkdir -p $D

soup() {  # soup K -> the checkpoint folder
  [ -e $D/k$1/config.json ] || .venv/bin/python results/SquareAssembly-v0/weight_average/soup.py --bc runs/c4_48k/act \
    --models $MODELS --scale $1 --out $D/k$1 >> $D/soup.log
  echo $D/k$1
}

evaluate() {  # evaluate CKPT OUT SEEDS... (50 episodes per test seed, 60 of the validation seed)
  local ckpt=$1 out=$2; shift 2
  [ -e $out/results.json ] && return
  local episodes=50 t0=$(date +%s); [ "$1" = 1000 ] && episodes=60
  rm -rf $out.tmp && .venv/bin/pacact eval --env $E --policy $ckpt --seeds "$@" --episodes $episodes --out $out.tmp \
    >> $D/eval.log 2>&1 && mv $out.tmp $out
  echo "WALL $(basename $out) $(( $(date +%s) - t0 )) s" >> $D/wall.txt
}

case $1 in
  validate) shift
    for M in $MODELS; do evaluate $M $D/val_$(basename $M) 1000; done
    for K in "$@"; do evaluate $(soup $K) $D/val_k$K 1000; done ;;
  test) evaluate $(soup $2) $D/test_k$2 22 32 42 ;;
esac
echo DONE "$@"
