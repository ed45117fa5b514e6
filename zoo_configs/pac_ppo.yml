# PAC-ACT hyperparameters, paper scale (GPU), in rl-baselines3-zoo's format. Run with:
#   pacact train --algo pac_ppo --env MetalTouch-Contour-v0 -conf zoo_configs/pac_ppo.yml --pretrained CKPT -f logs/
# Values from the paper, Sec. "PPO Training Configuration and Evaluation Metrics" unless noted.
# Timesteps count chunk decisions (one = c = 8 control steps).

MetalTouch-Contour-v0: &metal_touch
  n_envs: 16                      # paper: 16 parallel environments
  n_timesteps: !!float 4e4        # 4e4 chunks x 8 = 3.2e5 control steps (paper: ~320k total training steps)
  policy: 'ACTPolicy'
  n_steps: 64                     # 64 chunks = 512 control steps = one training episode per env (not in the paper)
  batch_size: 32                  # paper: minibatch 32
  n_epochs: 8                     # paper: 8 PPO epochs
  gamma: 0.99                     # paper: step-wise gamma; GAE uses Gamma = gamma^c
  gae_lambda: 0.95                # paper
  clip_range: 0.2                 # paper: epsilon
  ent_coef: 0.001                 # paper
  vf_coef: 0.5                    # SB3 default (paper: c_v, value not given)
  learning_rate: !!float 1e-6     # paper: actor lr 1e-6 (critic lr = 10 x: policy_kwargs critic_lr_scale)
  beta1: 3.0                      # paper: KL(pi_old || pi_theta) weight
  beta2: 2.0                      # paper: baseline-penalty weight (d in rad^2: penalty_space env, the default)
  cut_short: executed             # chunk-level MDP: a chunk cut short is scored over its executed actions (default)
  env_wrapper:
    - pacact_sb3.ChunkStepWrapper:
        n_action_steps: 8         # paper: c = 8 (pretrained c0 = 10)
  env_kwargs:
    cameras: [front, wrist]       # paper: two RGB cameras, 512 x 512
    image_size: 512
    visual_meshes: true           # detailed UR5e meshes: record the dataset with `pacact collect --visual-meshes`
  policy_kwargs: "dict(log_std_init=-5.5, critic_lr_scale=10.0, value_hidden=(256, 256))"  # paper: log sigma -5.5, critic 1e-5, MLP 256-256-1

MetalTouch-Diamond-v0:
  <<: *metal_touch
  n_timesteps: !!float 4e4        # paper: Diamond reaches 95% rollout success at ~250k steps
  env_kwargs:
    cameras: [front, wrist]
    image_size: 512
    visual_meshes: true

MetalTouch-Cross-v0:
  <<: *metal_touch
  env_kwargs:
    cameras: [front, wrist]
    image_size: 512
    visual_meshes: true

# robomimic Square Assembly (robosuite NutAssemblySquare, Panda, OSC_POSE delta actions at 20 Hz, 500-step
# horizon). Paper PPO values as above; what Square changes is noted.
SquareAssembly-v0:
  n_envs: 16                      # paper
  n_timesteps: !!float 4e4        # 3.2e5 control steps, Metal Touch's budget (the paper gives none for Square)
  policy: 'ACTPolicy'
  n_steps: 64                     # 64 chunks = 512 control steps: one 500-step episode per env (not in the paper)
  batch_size: 32                  # paper
  n_epochs: 8                     # paper
  gamma: 0.99                     # paper
  gae_lambda: 0.95                # paper
  clip_range: 0.2                 # paper
  ent_coef: 0.001                 # paper
  vf_coef: 0.5                    # SB3 default
  learning_rate: !!float 1e-6     # paper: actor lr 1e-6
  beta1: 3.0                      # paper
  beta2: 2.0                      # paper
  env_wrapper:
    - pacact_sb3.ChunkStepWrapper:
        n_action_steps: 8         # paper: c = 8
  env_kwargs:                     # robosuite's sparse success reward (its staged dense reward pays for hovering)
    cameras: [agentview, eye_in_hand]  # robomimic's two cameras ...
    image_size: 84                # ... at 84 x 84
  policy_kwargs: "dict(log_std_init=-3.0, critic_lr_scale=10.0, value_hidden=(256, 256))"  # paper: log sigma -3.0 for delta actions
