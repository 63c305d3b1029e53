# Flow-matching base policy (rectified-flow velocity, t: 0 noise -> 1 action, Euler sampling).
# Same network and budget as the diffusion preset.
policy:
  kind: flow
  horizon: 16
  n_action_steps: 8
  down_dims: [32, 64, 128]
  kernel_size: 5
  obs_hidden: 128
  cond_dim: 128
  token_dim: 64
  num_inference_steps: 10
  flow_noise: 0.0
  flow_time_scale: 100.0
train:
  steps: 6000
  batch_size: 128
  lr: 3.0e-3
  warmup_steps: 200
  ema: true
  ema_decay: 0.995
  proprio_noise: 0.05
  save_every: 1000
