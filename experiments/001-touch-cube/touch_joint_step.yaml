# issue 6: full VLS on touch_cube with the joint-speed limit (max_joint_step 0.1 rad per control
# step, the default) in the four conditions, on the seeds of touch_main (1000+), tabletop preset,
# mock VLM. Compare with touch_main's vls row (measured without the limit).
#   vls eval --suite experiments/001-touch-cube/touch_joint_step.yaml --workers 2 --out outputs/steering_eval/touch_joint_step
name: touch_joint_step
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position, none, distractor, swap]
methods: [vls]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0.1", "steering.precondition=none"]
