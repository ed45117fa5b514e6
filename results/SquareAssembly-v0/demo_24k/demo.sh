#!/usr/bin/env bash
# Session 47 (runs/s47/demo_square_24k): `pacact demo` for Square with the square_cpu_24k BC, the whole demo as one
# command. Its first two stages were pre-seeded from session 46 (../bc_levers/): the dataset of `pacact demo ...
# --until collect` into runs/s46 (record_dataset seed 0, the demo's own call: 600 demonstrations, 92,578 frames,
# 487 s alone) and the BC of `bc_levers/run.sh 24k` (pretrain seed 0, square_cpu_24k's values, 2,359 s beside a
# second process), which the demo's pretrain stage would repeat call for call. Without runs/s46 the demo records and
# pretrains them itself. The demo then ran evaluate BC, PAC-ACT training (three seeds, two at a time, validation
# every 6,000 chunks on 30 episodes), export, the six test evaluations and the report; rerun with `--results
# results` to copy the report (all stages skipped).
set -uo pipefail
cd "$(dirname "$0")/../../.."; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/s47/demo_square_24k; mkdir -p $D
[ -e runs/s46/dataset ] && [ ! -e $D/dataset ] && cp -r runs/s46/dataset $D/dataset
[ -e runs/s46/bc_24k/model.safetensors ] && [ ! -e $D/act ] && cp -r runs/s46/bc_24k $D/act
.venv/bin/pacact demo --env SquareAssembly-v0 --out $D --demonstrations 600 --pretrain-preset square_cpu_24k \
    --pretrain-steps 24000 --validation-freq 6000 --validation-episodes 30 "$@"
