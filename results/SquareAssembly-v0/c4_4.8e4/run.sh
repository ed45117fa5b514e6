#!/usr/bin/env bash
# Session 37: does Square at c = 4 keep rising past 2.4·10⁴ chunks? The demo's stages of ../demo_c4/demo.sh (the same
# 600 demonstrations, square_cpu BC, zoo cpu section, now at c = 4 by itself), rebuilt in a new run folder (session
# 36's continuation was lost with its machine), then seeds 22 and 32 trained in one go to 4.8·10⁴ chunks (1.9·10⁵
# control steps; the paper's budget is ~3.2·10⁵), no validation (final models only), a checkpoint every 2,000 chunks.
# Then each seed's final model and its 2.4·10⁴-chunk checkpoint on the 150 test episodes. Two lanes (a: prep, seed 22;
# b: seed 32), at most two processes on the 2 cores. Resumable: rerun the same lanes. Session 38 added lane c (seed
# 42, the same way, beside other work).
#   nohup bash results/SquareAssembly-v0/c4_4.8e4/run.sh a > runs/c4_48k_lane_a.log 2>&1 &
set -uo pipefail
cd "$(dirname "$0")/../../.."; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/c4_48k; E=SquareAssembly-v0; mkdir -p $D
prep() {
  [ -e $D/act ] && return
  .venv/bin/python - <<PY >> $D/prep.log 2>&1
import json, time
from pathlib import Path
import torch
torch.set_num_threads(1)
from pacact_envs.recording import record_dataset
from pacact_sb3.demo import ZOO_CPU, recording_options
from pacact_sb3.pac_ppo import PACPPO
from pacact_sb3.pretrain import get_preset, pretrain
from pacact_sb3.zoo import build_run
out = Path("$D"); timings_file = out / "timings.json"
timings = json.loads(timings_file.read_text()) if timings_file.exists() else {}
def stage(name, done, work):
    if done:
        return
    start = time.perf_counter(); work(); timings[name] = time.perf_counter() - start
    timings_file.write_text(json.dumps(timings, indent=2)); print(name, round(timings[name]), "s", flush=True)
preset = get_preset("square_cpu")
env_kwargs = build_run(ZOO_CPU, "$E", algo_cls=PACPPO).env_kwargs
stage("collect", (out / "dataset").exists(), lambda: record_dataset(
    "$E", 600, out / "dataset", seed=0, variability=1.0, environment_state=preset.environment_state, cameras=(),
    **recording_options(env_kwargs)))
stage("pretrain", (out / "act").exists(), lambda: pretrain(
    out / "dataset", out / "act", preset="square_cpu", steps=12000, resume=True, seed=0, log_dir=out / "act_tb"))
PY
}
run_dir() { echo $D/logs/pac_ppo/${E}_s$1; }
train() {
  [ -e $(run_dir $1)/final_model.zip ] && return
  local t0=$(date +%s)
  .venv/bin/pacact train --algo pac_ppo --env $E -conf zoo_configs/pac_ppo_cpu.yml --pretrained $D/act -f $D/logs \
    --seed $1 -n 48000 --eval-freq 0 --save-freq 2000 --no-progress >> $D/train_s$1.log 2>&1
  echo "WALL train_s$1 $(( $(date +%s) - t0 )) s" >> $D/wall.txt
}
evaluate() {  # name model seed: one model on the 150 test episodes -> $D/eval_<name>_s<seed>.json
  [ -e $D/eval_$1_s$3.json ] || [ ! -e $2 ] && return
  local t0=$(date +%s)
  .venv/bin/python -c "
import json
from pacact_sb3.demo import _evaluate_one
r = _evaluate_one(('$2', 'PAC-ACT s$3 $1', '$E', [22, 32, 42], 50, None))
open('$D/eval_$1_s$3.json.tmp', 'w').write(json.dumps(r))" >> $D/eval.log 2>&1 && mv $D/eval_$1_s$3.json.tmp $D/eval_$1_s$3.json
  echo "WALL eval_$1_s$3 $(( $(date +%s) - t0 )) s" >> $D/wall.txt
}
lane() {  # seed
  train $1; evaluate final $(run_dir $1)/final_model.zip $1
  evaluate 24k $(run_dir $1)/checkpoints/rl_model_24000_steps.zip $1
}
case $1 in
  a) prep; lane 22 ;;
  b) until [ -e $D/act/model.safetensors ]; do sleep 30; done
     lane 32 ;;
  c) lane 42 ;;
esac
echo DONE $1
