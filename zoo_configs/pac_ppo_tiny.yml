# PAC-ACT at test scale (seconds): `pacact reproduce ... --budget tiny` and tests/test_reproduce.py. The cpu preset's
# observation (state-only) with 2 envs, 8-chunk rollouts, one epoch; not for results.

MetalTouch-Contour-v0: &metal_touch
  n_envs: 2
  n_timesteps: 16
  policy: 'ACTPolicy'
  n_steps: 8
  batch_size: 8
  n_epochs: 1
  learning_rate: lin_1e-4
  beta1: 3.0
  beta2: 2.0
  env_wrapper:
    - pacact_sb3.ChunkStepWrapper:
        n_action_steps: 4
  env_kwargs:
    cameras: []
    environment_state: true
  policy_kwargs: "dict(log_std_init=-5.5)"

MetalTouch-Diamond-v0:
  <<: *metal_touch

MetalTouch-Cross-v0:
  <<: *metal_touch
