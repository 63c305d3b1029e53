# issue 6: full VLS with the executed joint targets rate-limited to 0.1 rad per control step
# (max_joint_step, vls/runner.py) on both tasks and all four conditions, on the seeds of the
# main tables (1000+), tabletop preset, mock VLM. Compare with the vls rows of touch_main and
# place_xy_weight (measured without the limit).
#   vls eval --suite configs/suites/joint_step.yaml --workers 2 --out outputs/steering_eval/joint_step
name: joint_step
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position, distractor, none, swap]
methods: [vls]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0.1"]
