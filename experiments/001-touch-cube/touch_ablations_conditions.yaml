# issue 6: base and the touch_cube sampler ablations with the defaults (split bounds, task space,
# joint-speed limit) in the other three conditions; `position` is in
# touch_ablations_gripper_bound.yaml and touch_ablations_task_space.yaml (base), the `vls` rows
# in gripper_bound.yaml.
#   vls eval --suite experiments/001-touch-cube/touch_ablations_conditions.yaml --workers 2 --out outputs/steering_eval/touch_ablations_conditions
name: touch_ablations_conditions
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [distractor, swap, none]
methods: [base, vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-mcmc]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
