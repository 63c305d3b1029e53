# issue 6: the touch_cube sampler ablations under `position` with the defaults after the clip
# bounds were split by channel (gripper_bound.yaml holds the `vls` row; `base` and `best-of-n`
# keep the plain clip and are unchanged, see touch_ablations_task_space.yaml).
#   vls eval --suite experiments/001-touch-cube/touch_ablations_gripper_bound.yaml --workers 2 --out outputs/steering_eval/touch_ablations_gripper_bound
name: touch_ablations_gripper_bound
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position]
methods: [vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-mcmc]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
