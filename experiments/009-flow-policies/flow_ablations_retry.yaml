# issue 6: the flow place_cube ablations under `position` with the defaults (the tabletop
# preset's flow_noise 1.0 and the retried grasp), paired by seed with the flow `vls` row of
# flow_noise.yaml at 1.0; the README's table of them. (`vls-no-mcmc` is full VLS for flow, M = 1.)
#   vls eval --suite experiments/009-flow-policies/flow_ablations_retry.yaml --workers 2 --out outputs/steering_eval/flow_ablations_noise
# With --set steering.flow_noise=0.5 (into outputs/steering_eval/flow_ablations_retry) it pairs
# with retry.yaml's flow `vls` row instead.
name: flow_ablations_retry
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position]
methods: [vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-hold]
policies: [flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
