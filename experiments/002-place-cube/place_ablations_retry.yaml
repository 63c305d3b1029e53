# issue 6: the place_cube ablations under `position` with the defaults of retry.yaml (the
# retried grasp opens the gripper by command and looks again, front and wrist cameras), paired
# by seed with its `vls` row; diffusion policy. `base` is unsteered (no controller, no retry)
# and is not rerun.
#   vls eval --suite experiments/002-place-cube/place_ablations_retry.yaml --workers 2 --out outputs/steering_eval/place_ablations_retry
name: place_ablations_retry
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position]
methods: [vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-hold, vls-no-mcmc, vls-fixed-lambda, vls-single-threshold]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
