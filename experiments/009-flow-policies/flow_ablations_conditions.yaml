# issue 6: the flow place_cube ablations in distribution and under `distractor` and `swap` with
# the defaults (the tabletop preset, flow_noise 1.0, and the retried grasp), paired by seed with
# the flow `vls` rows of flow_noise.yaml at 1.0; `position` is flow_ablations_retry.yaml.
# (`vls-no-mcmc` is full VLS for flow, M = 1.)
#   vls eval --suite experiments/009-flow-policies/flow_ablations_conditions.yaml --workers 2 --out outputs/steering_eval/flow_ablations_conditions
name: flow_ablations_conditions
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [distractor, swap, none]
methods: [vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-hold]
policies: [flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
