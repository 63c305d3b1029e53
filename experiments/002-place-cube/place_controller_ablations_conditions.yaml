# issue 6: the place_cube controller ablations (no grasp hold, fixed λ, one threshold instead
# of the Schmitt trigger) in distribution and under `distractor` and `swap` with the defaults
# (retry.yaml), diffusion policy, paired by seed with its `vls` rows; `position` is
# place_ablations_retry.yaml.
#   vls eval --suite experiments/002-place-cube/place_controller_ablations_conditions.yaml --workers 2 --out outputs/steering_eval/place_controller_ablations_conditions
name: place_controller_ablations_conditions
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [distractor, swap, none]
methods: [vls-no-hold, vls-fixed-lambda, vls-single-threshold]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
