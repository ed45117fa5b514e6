#!/usr/bin/env bash
# One change against the c = 4 preset (session 44): ReplayFailedStarts inside the ChunkStepWrapper, replay_prob 0.5
# (half the unseeded resets restart a start state that a training episode failed), through ../c4_variant.sh: from
# ../c4_4.8e4's BC, 2.4·10⁴ chunks, then the final model on the 150 test episodes. The control is ../c4_4.8e4's
# 2.4·10⁴-chunk checkpoint of the same seed. Usage: run.sh SEED...  (one lane; at most two lanes at once)
cd "$(dirname "$0")/../../.."
WRAPPERS="[{'pacact_sb3.ReplayFailedStarts': {'replay_prob': 0.5}}, {'pacact_sb3.ChunkStepWrapper': {'n_action_steps': 4}}]"
exec bash results/SquareAssembly-v0/c4_variant.sh runs/s44/replay "replay 0.5" "env_wrapper:$WRAPPERS" "$@"
