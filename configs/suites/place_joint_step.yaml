# issue 6: full VLS on place_cube with the executed joint targets rate-limited to 0.1 rad per
# control step (max_joint_step, vls/runner.py), under the perturbations where it fell short, on
# the seeds of place_xy_weight (1000+), tabletop preset, mock VLM. Compare with its vls rows.
#   vls eval --suite configs/suites/place_joint_step.yaml --workers 2 --out outputs/steering_eval/place_joint_step
name: place_joint_step
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position, distractor]
methods: [vls]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0.1"]
