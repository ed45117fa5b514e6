#!/usr/bin/env bash
# Session 38: what the exploration noise finds on the states the final model fails. The rescue probe of probe.sh
# (seed 22's exported final model, the zoo section's noise and its 256-step episodes, shaped reward, c = 4) on 120
# probe start states (reset seeds 556·10⁴ + i and 557·10⁴ + i, i < 60: neither test nor validation), sampling
# (8 rollouts per state, at the training log σ −2.5 and at −1.5) only the states whose deterministic rollout fails.
# Two processes side by side, then the same at log σ −3.0; then `trace`: how the failures among 60 validation
# episodes spend their 500 steps.
set -uo pipefail
cd "$(dirname "$0")/../../.."; export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 HF_HUB_OFFLINE=1
D=runs/c4_48k; C=$D/act_pacact_s22; O=results/SquareAssembly-v0/c4_4.8e4
[ -e $C ] || .venv/bin/pacact export --model $D/logs/pac_ppo/SquareAssembly-v0_s22/final_model.zip --out $C
for s in 556 557; do
  .venv/bin/python benchmarks/noise_scale.py --checkpoint $C --env SquareAssembly-v0 --episodes 60 --seed $s \
    --n-action-steps 4 --log-std -2.5 -1.5 --spaces normalized --noise-correlation 0.9 --samples 8 \
    --only-mean-failures --env-kwargs '{"reward_mode": "shaped", "max_episode_steps": 256}' \
    --json $O/failprobe_$s.json 2>&1 | grep -v "^Loading weights" > $O/failprobe_$s.txt &
done
wait
# then, the same at log σ −3.0, and the solved states of probe.sh at −3.0 (two processes beside the training runs)
for s in 556 557; do
  .venv/bin/python benchmarks/noise_scale.py --checkpoint $C --env SquareAssembly-v0 --episodes 60 --seed $s \
    --n-action-steps 4 --log-std -3.0 --spaces normalized --noise-correlation 0.9 --samples 8 \
    --only-mean-failures --env-kwargs '{"reward_mode": "shaped", "max_episode_steps": 256}' \
    --json $O/failprobe3_$s.json 2>&1 | grep -v "^Loading weights" > $O/failprobe3_$s.txt
done &
.venv/bin/python benchmarks/noise_scale.py --checkpoint $C --env SquareAssembly-v0 --episodes 20 --n-action-steps 4 \
  --log-std -3.0 --spaces normalized --noise-correlation 0.9 --samples 8 \
  --env-kwargs '{"reward_mode": "shaped", "max_episode_steps": 256}' --json $O/rescue3_s22.json 2>&1 \
  | grep -v "^Loading weights" > $O/rescue3_s22.txt
wait
.venv/bin/python benchmarks/square_diagnosis.py trace $C 60 2>&1 | grep -v "^Loading weights" > $O/trace_s22.txt
