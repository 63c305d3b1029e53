# issue 6: full VLS on touch_cube with task-space guidance (steering.precondition=task_space) and
# the joint-speed limit in the four conditions, on the seeds of touch_joint_step (1000+), tabletop
# preset, mock VLM. Compare with touch_joint_step.
#   vls eval --suite experiments/001-touch-cube/touch_task_space_joint_step.yaml --workers 2 --out outputs/steering_eval/touch_task_space_joint_step
name: touch_task_space_joint_step
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position, none, distractor, swap]
methods: [vls]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0.1", "steering.precondition=task_space"]
