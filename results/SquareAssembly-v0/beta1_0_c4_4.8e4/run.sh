#!/usr/bin/env bash
# Session 45: ../beta1_0_c4's runs (β1 = 0, runs/s44/beta1_0) continued from their 2.4·10⁴-chunk checkpoints to
# 4.8·10⁴ chunks, through ../c4_variant.sh (N_CHUNKS=48000), then the final model on the 150 test episodes. The
# control is ../c4_4.8e4's final model of the same seed (β1 = 3.0, one uninterrupted 4.8·10⁴-chunk run). A resumed run
# is the same training as an uninterrupted one up to the environments' episodes in progress at 2.4·10⁴ (restarted)
# and the random stream. Usage: run.sh SEED...  (one lane; at most two at once)
set -uo pipefail
cd "$(dirname "$0")/../../.."
D=runs/s45/beta1_0_48k
for S in "$@"; do  # seed the run folder with the 2.4·10⁴-chunk checkpoint, its config and tensorboard log
  SRC=runs/s44/beta1_0/logs/pac_ppo/SquareAssembly-v0_s$S R=$D/logs/pac_ppo/SquareAssembly-v0_s$S
  [ -e $R/config.yml ] || { mkdir -p $R/checkpoints && cp $SRC/checkpoints/rl_model_24000_steps.zip $R/checkpoints/ \
    && cp -r $SRC/tb $R/ && cp $SRC/config.yml $R/; } || exit 1
done
N_CHUNKS=48000 exec bash results/SquareAssembly-v0/c4_variant.sh $D "beta1 0 4.8e4" "beta1:0.0" "$@"
