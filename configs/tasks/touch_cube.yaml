# TabletopEnv preset for touch_cube: the fields of sim.env.EnvConfig.
# Load with sim.env.load_env_config("touch_cube", overrides=["layout.min_gap=0.04"]).
task: touch_cube
perturbation: none        # none | position | distractor | swap | color
seed: 0
control_dt: 0.1           # 10 Hz control ...
physics_dt: 0.002         # ... of 50 physics steps each
settle_time: 0.1          # seconds simulated at reset so objects come to rest
home_noise: 0.0           # std [rad] of noise on the ready pose at reset
render_backend: auto      # auto | gl | raycast (GL-free depth + segmentation)
layout:
  min_gap: 0.03           # free space between object footprints [m]
  cube_yaw_range: 0.25    # cube yaw ~ U(-0.25, 0.25) rad
  other_yaw_range: 3.141592653589793
  max_tries: 200
  max_restarts: 20
camera:
  front_pos: [1.30, 0.0, 0.72]
  front_target: [0.47, 0.0, 0.02]
  front_fovy: 50.0
