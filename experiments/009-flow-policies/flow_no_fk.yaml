# issue 6: flow place_cube without FK resampling in the other three conditions, after
# `vls-no-fk` placed 44/50 under `position` against 36/50 for full VLS (flow_ablations.yaml).
#   vls eval --suite experiments/009-flow-policies/flow_no_fk.yaml --workers 2 --out outputs/steering_eval/flow_no_fk
name: flow_no_fk
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none, distractor, swap]
methods: [vls-no-fk]
policies: [flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0.1"]
