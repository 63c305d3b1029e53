task: touch_cube
instruction: touch the moon
method: vls
policy: diffusion
perturbation: none
targets: {}
preset: ''
episodes: 1
seed: 0
device: cpu
max_steps: 0
action_steps: 0
threads: 1
record: true
video:
  enabled: true
  camera: front
  width: 320
  height: 240
  scale: 2
  fps: 10.0
steering:
  batch_size: 20
  num_steps: 10
  guidance: true
  lambda_max: 100.0
  score_on: noisy
  guidance_clip: null
  rbf: true
  rbf_coef: 20.0
  rbf_early_fraction: 0.3
  rbf_kernel: paper
  rbf_eps: 0.001
  mcmc_steps: null
  fk: true
  fk_tau: 1.0
  fk_potential: difference
  resample: multinomial
  resample_trigger: ess
  ess_threshold: 0.5
  resample_interval: 1
  flow_noise: 0.5
  eta: 1.0
  clip_x0: 1.0
  clip_output: 1.0
  select: best
controller:
  adaptive: true
  slope: 25.0
  offset: 0.8
  switching: schmitt
  r_high: 0.8
  r_low: 0.6
  single_threshold: null
  gripper_trigger: true
  gripper_threshold: 0.5
  max_vlm_queries: 10
  fallback: eq9
perception:
  cameras:
  - front
  width: 320
  height: 240
  max_depth: 3.0
  keypoints_per_object: 5
  kmeans_n_init: 1
  max_points_per_object: 1500
  merge_radius: 0.05
  workspace_bounds:
  - - 0.12
    - 1.1
  - - -0.8
    - 0.8
  - - -0.02
    - 0.6
  threads: 1
  on_missing: error
  seed: 0
  segmentation:
    name: oracle
    min_mask_pixels: 25
    max_mask_fraction: 0.4
    erode_pixels: 1
    seed: 0
    classical:
      plane_distance: 0.004
      plane_iterations: 300
      plane_sample: 6000
      min_table_fraction: 0.15
      max_table_tilt_deg: 10.0
      min_height: 0.004
      max_height: 0.35
      dbscan_eps: 0.01
      dbscan_eps_pixels: 2.5
      dbscan_min_points: 5
      flat_height: 0.025
      tall_height: 0.07
      max_extent: 0.35
      ground_height: 0.02
      min_family_pixels: 20
      colors:
        min_value: 35
        min_saturation: 60
        pink_saturation: 150
        pink_value: 150
        brown_value: 190
        white_value: 185
        black_value: 60
    sam:
      checkpoint: null
      model_type: vit_b
      device: cpu
      points_per_side: 16
  features:
    name: color_normal
    normal_radius: 0.015
    normal_max_nn: 20
    dinov2_checkpoint: null
    device: cpu
vlm:
  backend: mock
  model: ''
  base_url: http://127.0.0.1:11434/v1
  api_key_env: null
  timeout_s: 120.0
  max_retries: 2
  backoff_s: 1.0
  max_repairs: 3
  temperature: 0.0
  max_tokens: 2048
  send_images: true
  cache_dir: null
  replay_from: null
  record_to: null
  patterns:
  - tabletop
