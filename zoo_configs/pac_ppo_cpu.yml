# PAC-ACT hyperparameters, CPU preset (2 cores), in rl-baselines3-zoo's format. Run with:
#   pacact train --algo pac_ppo --env MetalTouch-Contour-v0 -conf zoo_configs/pac_ppo_cpu.yml --pretrained CKPT -f logs/
# It pairs with `pacact pretrain --preset cpu` (state-only ACT: joints + the part's position, no cameras).
# What differs from the paper (zoo_configs/pac_ppo.yml) and why is noted on each line; the measurements behind the
# Metal Touch values are in README, "Why post-training did not converge" (results/diagnosis/).

MetalTouch-Contour-v0: &metal_touch
  n_envs: 4                       # paper 16: 2 cores
  n_timesteps: !!float 2.4e4      # 2.4e4 chunks x 10 = 2.4e5 control steps (paper ~3.2e5): Contour's final models
                                  # 88.9% +- 6.0% at 1.2e4, 97.6% +- 1.4% at 2.4e4 (the validation curves still rose)
  policy: 'ACTPolicy'
  n_steps: 64                     # one 512-step episode per env per rollout, as in the paper preset
  batch_size: 32                  # paper
  n_epochs: 4                     # paper 8: the update dominates on CPU
  gamma: 0.99                     # paper
  gae_lambda: 0.95                # paper
  clip_range: 0.2                 # paper
  ent_coef: 0.001                 # paper
  learning_rate: !!float 2e-6     # paper 1e-6: moved the policy too little in 1.2e4 chunks (critic 10x: critic_lr_scale)
  beta1: 3.0                      # paper
  beta2: 2.0                      # paper
  env_wrapper:
    - pacact_sb3.ChunkStepWrapper:
        n_action_steps: 10        # paper 8; the cpu BC policy lost 14-25 points of success executing 8 of its
                                  # c0 = 10 actions (measured), so the cpu run keeps c = c0 = 10
  env_kwargs:
    cameras: []                   # state-only variant (the cpu pretrain preset)
    environment_state: true
  normalize_values: true          # not in the paper: standardised value targets (PopArt-preserving)
  cut_short: executed             # the chunk-level MDP's meaning (the default): only executed actions in log pi
  # sigma in the checkpoint's normalised action units (x the demonstrations' action std per joint), not rad:
  # env-unit log sigma -5.0 put 11x its demonstrated spread of noise on wrist_2 and force spikes in 96% of
  # stochastic episodes (return variance 96% force penalty); normalised -2.5 keeps rollouts near the BC policy.
  # noise_correlation 0.9 (AR(1) along the chunk, not in the paper): with independent noise the sampled policy's
  # success came from the noise's step-to-step jitter (97% sampled vs 81% for its mean; the same models sampled
  # with correlated noise 80-82%), which the deployed mean cannot copy; with it the Contour final means rose from
  # 77.8% +- 3.3% to 88.9% +- 6.0% on the 150 test episodes (same seeds), Diamond's 89.3% to 99.6%, Cross's 45.8% to
  # 68.0% (README, "Why post-training did not converge", lead 7)
  policy_kwargs: "dict(log_std_init=-2.5, noise_space='normalized', critic_lr_scale=10.0, noise_correlation=0.9)"

MetalTouch-Diamond-v0:
  <<: *metal_touch
  n_timesteps: !!float 1.2e4      # half of Contour's: BC + 10 points is reached at 1.2e4 (~20 min for 3 seeds at once)
  env_kwargs:
    cameras: []
    environment_state: true
    progress_state: true          # not in the paper: the touched regions appended to the state (Diamond goes down
                                  # and up the same line at each stop). Pairs with `pacact pretrain --preset
                                  # cpu_k20` on `pacact collect ... --environment-state --progress-state`: BC 78%
                                  # (without the flags 32%; README, "BC on Diamond and Cross")

MetalTouch-Cross-v0:
  <<: *metal_touch
  n_timesteps: !!float 1.2e4      # half of Contour's: BC + 10 points is reached at 1.2e4 (~20 min for 3 seeds at once)
  env_kwargs:
    cameras: []
    environment_state: true
    progress_state: true          # not in the paper: Cross revisits the centre (with --preset cpu_k20, README)

# Square Assembly (robosuite NutAssemblySquare, OSC delta actions at 20 Hz, 500-step horizon), state-only:
# pairs with `pacact pretrain --preset square_cpu_24k` (or square_cpu, half the steps) on a dataset recorded with
# cameras=(), the nut pose and handle_state (`pacact collect --handle-state`; `pacact demo` records what this section
# observes). From square_cpu_24k's BC this section scores 92.0% +- 0.9% (seeds 22 / 32 / 42; five seeds 91.5% +- 1.1%;
# results/SquareAssembly-v0/critic_warmup/). Without its critic warm-up (before session 55): 87.1% +- 0.8% from that
# BC, 81.2% +- 1.9% from square_cpu's, 92.2% +- 0.8% from a BC pretrained 36,000 steps (71.3%, above issue 13's band).
# Measured figures: README, "Square Assembly"; results/SquareAssembly-v0/.
SquareAssembly-v0:
  n_envs: 4                       # paper 16: 2 cores; 16 here measured no better at the same chunks (56.3% vs 58.0%,
                                  # results/SquareAssembly-v0/n_envs_16/) and no faster per chunk
  n_timesteps: 28096              # 4,096 chunks of critic warm-up (critic_warmup_steps below) + 2.4e4 chunks of
                                  # actor updates, as many as before it: 9.6e4 control steps (paper budget ~3.2e5),
                                  # ~600 episodes; 1,341-1,631 s per seed without validation, two at once on 2 cores.
                                  # Without the warm-up, 4.8e4 chunks: 83.0% on seeds 22/32 vs 81.0% at their 2.4e4
                                  # checkpoints, no measurable gain (results/SquareAssembly-v0/c4_4.8e4/)
  policy: 'ACTPolicy'
  n_steps: 64                     # 64 chunks = 256 control steps per env per rollout (SB3 bootstraps the rest)
  batch_size: 32                  # paper
  n_epochs: 4                     # paper 8: the update dominates on CPU
  gamma: 0.99                     # paper
  gae_lambda: 0.95                # paper
  clip_range: 0.2                 # paper
  ent_coef: 0.001                 # paper
  learning_rate: !!float 1e-6     # paper (critic 10x: critic_lr_scale). Metal Touch's cpu 2e-6 with the sigma below
                                  # moved the policy too far here (seed 22, 2048 chunks: approx KL up to 0.96, clip
                                  # fraction 0.37-0.48, the rollouts' mean return falling from 4.7 to 0.1)
  beta1: 3.0                      # paper. 0: 84.2% vs 81.3% (results/SquareAssembly-v0/beta1_0_c4/), then 80.4% on
                                  # three other seeds (beta1_0_c4_run2/: 6 models vs 9 at 3.0, p 0.37): kept
  beta2: 2.0                      # paper
  env_wrapper:
    - pacact_sb3.ChunkStepWrapper:
        n_action_steps: 4         # paper 8. The BC replanning every 4 steps instead of its c0 = 10 scores 76.0% vs
                                  # 60.0% on the 150 test episodes (600 demonstrations, 12,000 steps), and PAC-ACT
                                  # from it 82.4% +- 1.1%, every seed above that BC at c = 4 (p 0.012-0.077;
                                  # results/SquareAssembly-v0/, the demo of session 35). At c = 2: 80.0% +- 0.9%,
                                  # no seed significantly above its BC at c = 2 (its demo_c2/); at c = 8: 65.6%
                                  # (chunk_length/). Runs before session 32 (Square5, ...) used 8, sessions 32-34 2.
                                  # The same BC executing 2 scores 83.3%, level with every PAC-ACT model here
                                  # (session 39, results/SquareAssembly-v0/execution_horizon/)
                                  # - pacact_sb3.ReplayFailedStarts: {replay_prob: 0.5} listed before it: 79.6% vs
                                  # 81.3% (results/SquareAssembly-v0/replay_failed_starts/), not kept
  env_kwargs:
    cameras: []                   # state-only variant: eef pose + gripper, the nut's pose
    environment_state: true
    handle_state: true            # + the handle's position relative to the end effector (10-d): BC 48.7% vs 42.0%
                                  # on the 150 test episodes, same 200 demonstrations and 6,000 steps
    max_episode_steps: 256        # training horizon (evaluation keeps 500), not in the paper: 10 of the BC's 11
                                  # validation successes end by step 240, one after a retry at 423; its failures run
                                  # to 500 (benchmarks/square_diagnosis.py timeline), so 500 gave ~4 episodes/update
    reward_mode: shaped           # not in the paper (it gives no Square reward): one-time stage bonuses 1 each
                                  # (grasped, lifted, aligned, inserted), success +5, -0.01 / -0.1 per step above
                                  # 30 / 60 N (SquareRewardConfig). robosuite's sparse reward gave about one success
                                  # per rollout and no measurable gain (24% vs 22% before training, README)
  normalize_values: true          # not in the paper: Metal Touch's critic fix (standardised value targets)
  critic_warmup_steps: 4096       # not in the paper: the first 16 rollouts train the critic only (the actor and log
                                  # sigma stay the BC). Without it the critic explains -0.09-0.04 of the returns at the
                                  # actor's first updates, with it 0.37-0.59; from square_cpu_24k's BC 92.0% +- 0.9%
                                  # vs 87.1% +- 0.8% (same seeds; adopted on 150 validation episodes per model, 400 vs
                                  # 387 of 450; results/SquareAssembly-v0/critic_warmup/)
  cut_short: executed             # the chunk-level MDP's meaning (the default)
  # sigma in the checkpoint's normalised action units (x the demonstrations' action std per dimension), not the
  # paper's log sigma -3.0 in action units: the rotation deltas' demonstrated std is 0.018 / 0.048 / 0.25, so
  # sigma 0.05 put 2.8x / 1.0x / 0.2x their spread of noise on them; measured with it (seeds 22, 32, 4096 chunks):
  # stochastic rollouts succeeded 4.6% / 0% against the deterministic BC's 10% on validation. Normalised -2.5
  # (Metal Touch's) gives sigma 0.029 on the position deltas and <= 0.02 on the rotations. noise_correlation 0.9 as
  # Metal Touch (its measured effect above)
  policy_kwargs: "dict(log_std_init=-2.5, noise_space='normalized', critic_lr_scale=10.0, noise_correlation=0.9)"
