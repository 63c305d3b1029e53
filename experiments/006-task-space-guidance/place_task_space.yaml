# issue 6: full VLS on place_cube with task-space guidance (steering.precondition=task_space,
# vls/steering/task_space.py) under the perturbations where joint-space guidance fell short, on
# the seeds of place_xy_weight (1000+), tabletop preset, mock VLM. Compare with its vls rows.
#   vls eval --suite experiments/006-task-space-guidance/place_task_space.yaml --workers 2 --out outputs/steering_eval/place_task_space
name: place_task_space
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position, distractor]
methods: [vls]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0", "steering.precondition=task_space"]
