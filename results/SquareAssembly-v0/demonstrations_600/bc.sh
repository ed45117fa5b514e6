#!/usr/bin/env bash
# s30: Square BC against demonstrations (200 → 400 → 600), then PAC-ACT on the better one.
# Lane $1 (a | b). The first 200 demonstrations are runs/dp/Square/dataset (reset seeds 0..199), the next two 200s
# runs/s30/ds_200 (200..399) and ds_400 (400..599), merged by LeRobot's own `lerobot-edit-dataset` merge.
set -uo pipefail
cd /work/main
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
LANE=$1; R=runs/s30
wall() { echo "WALL $1 $(( $(date +%s) - $2 )) s" >> $R/timings.txt; }
merge() {  # out roots...
  local out=$1; shift
  [ -e $out/meta/info.json ] && return
  local ids=() roots=()
  for d in "$@"; do ids+=("\"local/SquareAssembly-v0\""); roots+=("\"$d\""); done
  .venv/bin/lerobot-edit-dataset --operation.type merge --new_repo_id local/SquareAssembly-v0 --new_root $out \
    --operation.repo_ids "[$(IFS=,; echo "${ids[*]}")]" --operation.roots "[$(IFS=,; echo "${roots[*]}")]" \
    && cp runs/dp/Square/dataset/meta/pacact_rendering.json $out/meta/
}
pretrain() {  # N
  [ -e $R/bc$1/config.json ] && return; local s=$(date +%s)
  .venv/bin/pacact pretrain --dataset $R/dataset$1 --preset square_cpu --out $R/bc$1 > $R/pretrain$1.log 2>&1
  wall pretrain$1 $s
}
val() {  # N
  [ -e $R/val_bc$1/results.json ] && return; local s=$(date +%s)
  .venv/bin/pacact eval --env SquareAssembly-v0 --policy $R/bc$1 --episodes 30 --seeds 1000 --out $R/val_bc$1 > $R/val_bc$1.log 2>&1
  wall val_bc$1 $s
}
if [ $LANE = a ]; then
  while pgrep -f "pacact collect" > /dev/null; do sleep 10; done
  merge $R/dataset400 $PWD/runs/dp/Square/dataset $PWD/$R/ds_200 > $R/merge400.log 2>&1
  merge $R/dataset600 $PWD/runs/dp/Square/dataset $PWD/$R/ds_200 $PWD/$R/ds_400 > $R/merge600.log 2>&1
  touch $R/merged
  pretrain 600; val 600
else
  until [ -e $R/merged ]; do sleep 10; done
  pretrain 400; val 400
fi
echo DONE $LANE
