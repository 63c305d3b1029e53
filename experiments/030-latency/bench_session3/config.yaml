steering:
  batch_size: 20
  num_steps: 10
  guidance: true
  lambda_max: 10000.0
  score_on: x0_direct
  precondition: task_space
  precondition_damping: 0.01
  guidance_clip: 1.0
  guidance_x0_clip: null
  rbf: true
  rbf_coef: 20.0
  rbf_early_fraction: 0.3
  rbf_kernel: paper
  rbf_eps: 0.001
  mcmc_steps: null
  fk: true
  fk_tau: 0.003
  fk_potential: difference
  resample: multinomial
  resample_trigger: ess
  ess_threshold: 0.5
  resample_interval: 1
  flow_noise: 1.0
  eta: 1.0
  clip_x0: 2.0
  clip_output: 2.0
  clip_gripper: 1.0
  select: best
  grasp_hold: 0.05
  guidance_window:
  - 0.5
  - 1.0
  mcmc_window:
  - 0.8
  - 1.0
  mcmc_schedule: null
  fk_window:
  - 0.5
  - 1.0
preset: tabletop
policy: checkpoint diffusion_touch_cube
method: vls
device: cpu
B: 20
T: 16
steps: 10
repeats: 12
warmup: 2
seed: 0
