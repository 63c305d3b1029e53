# issue 6: the flow place_cube ablations under `position` with the defaults of retry.yaml,
# paired by seed with its flow `vls` row. (`vls-no-mcmc` is full VLS for flow, M = 1.)
#   vls eval --suite configs/suites/flow_ablations_retry.yaml --workers 2 --out outputs/steering_eval/flow_ablations_retry
name: flow_ablations_retry
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position]
methods: [vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-hold]
policies: [flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
