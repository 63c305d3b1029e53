# issue 6: full VLS on place_cube with the executed joint targets rate-limited to 0.1 rad per
# control step (max_joint_step, vls/runner.py) in the four conditions, on the seeds of
# place_xy_weight (1000+), tabletop preset, mock VLM. Compare with its vls rows (measured without
# the limit). Touch: touch_joint_step.yaml.
#   vls eval --suite experiments/005-joint-speed-limit/joint_step.yaml --workers 2 --out outputs/steering_eval/joint_step
name: joint_step
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position, distractor, none, swap]
methods: [vls]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0.1", "steering.precondition=none"]
