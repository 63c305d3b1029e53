# Diffusion base policy (ε-prediction, DDPM schedule with K = 100, DDIM sampling).
# Sized to train in about 10-15 minutes on one CPU core (see `vls train --help`).
policy:
  kind: diffusion
  horizon: 16
  n_action_steps: 8
  down_dims: [32, 64, 128]
  kernel_size: 5
  obs_hidden: 128
  cond_dim: 128
  token_dim: 64
  num_train_steps: 100
  num_inference_steps: 20
  eta: 0.0
  clip_sample: 1.0
train:
  steps: 6000
  batch_size: 128
  lr: 3.0e-3
  warmup_steps: 200
  ema: true
  ema_decay: 0.995
  proprio_noise: 0.05
  save_every: 1000
