#!/bin/bash
# Square BC against training steps and demonstrations (README, "Square Assembly"): square_cpu on a dataset
# recorded by `pacact collect --env SquareAssembly-v0 --episodes N --root DIR/datasetN --cameras --environment-state`
# (add --handle-state for that variant), trained in 2000-step increments (constant lr: one run), each stage
# evaluated on the 30 validation episodes (seed 1000), c0 = 10. Usage: benchmarks/square_bc_sweep.sh N DIR
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
cd "$(dirname "$0")/.."
N=$1; R=$2
for STEPS in ${STEPS_LIST:-2000 4000 6000}; do
  if [ ! -d $R/act${N}_$STEPS ]; then
    START=$(date +%s)
    .venv/bin/pacact pretrain --dataset $R/dataset$N --preset square_cpu --steps $STEPS --out $R/act$N $([ -d $R/act$N ] && echo --resume --overwrite) > $R/pretrain${N}_$STEPS.log 2>&1
    echo "N=$N pretrain to $STEPS: $(( $(date +%s) - START )) s" >> $R/timings.txt
    cp -r $R/act$N $R/act${N}_$STEPS
  fi
  if [ ! -f $R/eval_val_act${N}_$STEPS/results.json ]; then
    START=$(date +%s)
    .venv/bin/pacact eval --env SquareAssembly-v0 --policy $R/act${N}_$STEPS --episodes 30 --seeds 1000 --out $R/eval_val_act${N}_$STEPS > $R/eval_val_act${N}_$STEPS.log 2>&1
    echo "N=$N eval act${N}_$STEPS (30 val): $(( $(date +%s) - START )) s" >> $R/timings.txt
  fi
done
