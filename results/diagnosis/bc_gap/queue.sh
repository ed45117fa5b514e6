#!/bin/bash
# Sequential BC + eval jobs of the BC-gap diagnosis (one heavy process at a time on 2 shared cores).
# Each line of the job file: NAME KIND SEED [args...]; KIND = pacact (args: field=value) or lerobot (args: flags).
set -u
WT=/work/wt-bcgap; R=$WT/runs/bcgap; mkdir -p $R
export PYTHONPATH=$WT:$WT/envs OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
PY=/work/main/.venv/bin/python; BIN=/work/main/.venv/bin
DATA=${DATA:-/work/main/runs/bc/Contour/dataset}
while read -r NAME KIND SEED ARGS; do
  [ -z "$NAME" ] && continue; [ -e $R/$NAME/eval/results.json ] && continue
  mkdir -p $R/$NAME; t0=$(date +%s)
  if [ $KIND = pacact ]; then
    $PY $WT/results/diagnosis/bc_gap/pretrain_variant.py $DATA $R/$NAME/ckpt $SEED $ARGS > $R/$NAME/train.log 2>&1
    CK=$R/$NAME/ckpt
  else
    rm -rf $R/$NAME/lr
    $BIN/lerobot-train --dataset.repo_id=local/MetalTouch-Contour-v0 --dataset.root=/work/main/runs/byo/dataset \
      --policy.type=act --policy.device=cpu --policy.push_to_hub=false --policy.pretrained_backbone_weights=null \
      --wandb.enable=false --num_workers=0 --output_dir=$R/$NAME/lr --seed=$SEED \
      --steps=300 --batch_size=32 --save_freq=300 --log_freq=50 --policy.optimizer_lr=1e-4 \
      --policy.optimizer_lr_backbone=1e-4 --policy.dim_feedforward=1024 --policy.use_vae=false --policy.n_action_steps=10 \
      '--policy.normalization_mapping={"VISUAL": "MEAN_STD", "STATE": "MEAN_STD", "ENV": "MEAN_STD", "ACTION": "MEAN_STD"}' \
      $ARGS > $R/$NAME/train.log 2>&1
    CK=$R/$NAME/lr/checkpoints/000300/pretrained_model
  fi
  t1=$(date +%s)
  $BIN/pacact eval --env MetalTouch-Contour-v0 --policy $CK --episodes 50 --seeds 22 32 42 --out $R/$NAME/eval > $R/$NAME/eval.log 2>&1
  t2=$(date +%s)
  echo "{\"name\": \"$NAME\", \"kind\": \"$KIND\", \"seed\": $SEED, \"args\": \"$ARGS\", \"ckpt\": \"$CK\", \"train_s\": $((t1-t0)), \"eval_s\": $((t2-t1))}" > $R/$NAME/job.json
  echo "$(date +%T) done $NAME train $((t1-t0))s eval $((t2-t1))s"
done < $1
