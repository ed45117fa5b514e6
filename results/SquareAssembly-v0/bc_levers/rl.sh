#!/usr/bin/env bash
# Session 46: PAC-ACT from a BC lever of run.sh. The rule, written before either BC was validated: the first
# variant whose BC reaches >= 22 / 30 on the c = 4 validation (the preset's BC: 19 / 30; the 24k BC is validated
# first) is post-trained with the zoo preset unchanged (c4_variant.sh, `beta1:3.0` is the preset's own value),
# training seeds 22 / 32 / 42, 2.4·10⁴ chunks, final models on the 150 test episodes; the other variant stays a
# BC-level result. Compared with the preset's nine final models of the reference BC at this budget (81.2% ± 1.9%)
# and the issue's targets (every seed above its BC; mean >= 80% and >= its BC + 25 points).
# Session 48, written before any of its models existed: the 36k BC too (rl.sh 36k 22 32 42, then 52 62 as time
# allows), the same preset unchanged. The question: does the final success follow the BC it starts from (36k above
# 24k at c0 = 10 and on validation, below it at c = 2)? Compared with the 24k BC's five final models (88.0% +- 1.5%,
# Welch), with its own BC at c0 = 10 / c = 4 / c = 2 (exact McNemar per seed) and the issue's targets (BC + 25 for
# the 36k BC: 96.3%). Whatever the outcome, square_cpu_24k stays the preset (36k's BC is above the 40-70% band).
# Session 49, written before any of its models existed: the 24k BC of pretraining seed 1 (rl.sh 24k_s1 22 32 42:
# BC=runs/s46/bc_24k_s1, 70.0 / 76.7 / 82.7% at c0 = 10 / c = 4 / c = 2 against seed 0's 65.3 / 78.7 / 90.0%), the
# same preset unchanged. The question: at the same pretraining length, do the final models follow the BC's best
# execution (then below seed 0's, ~85%) or its c0 = 10 figure (then above)? Compared with the seed-0 BC's models of
# the same training seeds (exact McNemar) and its five (88.0% +- 1.5%, Welch), with its own BC at the three
# horizons, and the issue's targets (its BC + 25: 95.0%). square_cpu_24k with seed 0 stays the preset whatever the
# outcome (choosing the BC's seed by its post-training result would choose on the test episodes).
# Session 50, written before its models existed: seeds 52 / 62 from the 24k seed-1 BC rebuilt (run.sh 24k 1 again:
# session 49's machine was shut down with runs/s46, the BC and the seed-52 model it had measured, 137 / 150, with it;
# no file of that remains). rebuild.py checks the rebuilt BC against summary.json's counts; the two models are a
# second draw beside 22 / 32 / 42 (five-seed mean ± std, Welch against the seed-0 BC's five) whatever they score.
# Session 50 ran seed 52 only: its machine ran ~2.8x slower for its first half hour (collect 1,374 s against 487 s),
# so 62 did not fit; a session that has the rebuilt BC can run rl.sh 24k_s1 62.
# Session 51, written before its models existed (the rebuilt BC survived on session 50's machine): the issue's seeds
# 22 / 32 / 42 from the rebuilt seed-1 BC (rl.sh 24k_s1 22 42 & rl.sh 24k_s1 32; 61.3 / 80.0 / 88.0% at c0 = 10 /
# c = 4 / c = 2), the same preset unchanged. Chosen knowing that BC's figures and seed 52's 87.3%: it is the one
# build of the 24k recipe on this machine with a PAC-ACT model, so its three issue seeds say whether BC + 25
# (86.3%) and >= 80% hold as a three-seed mean from a BC in the 40-70% band, not only for one seed. Reported with
# seed 52 as four models of that BC, against it at the three horizons (exact McNemar per seed); the preset's target
# (seed-0 BC: 90.3%) stays not met whatever they score.
# Seed 62 (session 50's rule) follows on the lane that frees first: five models of that BC with 52.
# Session 51, second rule, written after 22 / 32 / 42 from the rebuilt BC (89.3 / 90.7 / 91.3%: BC + 25 met) and
# before any model of the seed-2 BC: that BC was chosen knowing seed 52's result, so the same three seeds from the
# one BC of the recipe never post-trained (rl.sh 24k_s2 22 42 & rl.sh 24k_s2 32; 58.7 / 78.0 / 80.7%, BC + 25 =
# 83.7%) test the finding on a BC not chosen by any result. Reported whatever they score; the preset stays.
# Session 52, written before its BC existed: the preset's own command with its own seed, rebuilt on this machine
# (run.sh 24k 0 -> bc_24k_s0; session 50 found that the same command gives another BC on another machine, so this is
# the BC a user of `pacact pretrain --preset square_cpu_24k` gets today, not session 46's 65.3%). The issue's seeds
# from it (rl.sh 24k_s0 22 42 beside run.sh's evaluations of it, then rl.sh 24k_s0 32), the same preset unchanged, reported
# whatever they score: against that BC at c0 = 10 / c = 4 / c = 2 (exact McNemar per seed) and its BC + 25, beside
# the four builds of this recipe already post-trained. The preset and its stored figures stay whatever the outcome.
# Usage: rl.sh VARIANT SEED...   (two lanes at a time)
set -uo pipefail
cd "$(dirname "$0")/../../.."
V=$1; shift
BC=runs/s46/bc_$V exec bash results/SquareAssembly-v0/c4_variant.sh runs/s46/rl_$V "bc $V" "beta1:3.0" "$@"
