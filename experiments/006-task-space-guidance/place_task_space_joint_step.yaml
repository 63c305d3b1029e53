# issue 6: full VLS on place_cube with task-space guidance (steering.precondition=task_space) and
# the joint-speed limit (max_joint_step 0.1) in the four conditions, on the seeds of
# joint_step (1000+), tabletop preset, mock VLM. Compare with joint_step's place rows.
#   vls eval --suite experiments/006-task-space-guidance/place_task_space_joint_step.yaml --workers 2 --out outputs/steering_eval/place_task_space_joint_step
name: place_task_space_joint_step
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [distractor, position, none, swap]
methods: [vls]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0.1", "steering.precondition=task_space"]
