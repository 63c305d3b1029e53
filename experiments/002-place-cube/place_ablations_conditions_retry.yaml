# issue 6: the place_cube sampler ablations in distribution and under `distractor` and `swap`
# with the retry defaults (retry.yaml), diffusion policy, paired by seed with its `vls` rows;
# `position` is place_ablations_retry.yaml.
#   vls eval --suite experiments/002-place-cube/place_ablations_conditions_retry.yaml --workers 2 --out outputs/steering_eval/place_ablations_conditions_retry
name: place_ablations_conditions_retry
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [distractor, swap, none]
methods: [vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-mcmc]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
