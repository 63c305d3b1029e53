# issue 6: the ablations with the bundled flow-matching policies under `position`, place_cube
# first; same seeds (1000+), preset and limit as flow_main.yaml. `vls-no-mcmc` is left out: flow
# policies take M = 1 update per step already, so it is full VLS.
#   vls eval --suite experiments/009-flow-policies/flow_ablations.yaml --workers 2 --out outputs/steering_eval/flow_ablations
name: flow_ablations
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position]
methods: [vls-no-grad, vls-no-fk, vls-no-rbf, vls-fixed-lambda, vls-single-threshold]
policies: [flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0.1"]
