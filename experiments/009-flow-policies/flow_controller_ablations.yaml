# issue 6: the flow place_cube controller ablations (fixed λ, one threshold instead of the
# Schmitt trigger) in all four conditions with the defaults (flow_noise 1.0, the retried grasp),
# paired by seed with the flow `vls` rows of flow_noise.yaml at 1.0.
#   vls eval --suite experiments/009-flow-policies/flow_controller_ablations.yaml --workers 2 --out outputs/steering_eval/flow_controller_ablations
name: flow_controller_ablations
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position, distractor, swap, none]
methods: [vls-fixed-lambda, vls-single-threshold]
policies: [flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
