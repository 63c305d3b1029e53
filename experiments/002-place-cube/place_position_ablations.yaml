# issue 6: the place_cube ablations under `position` (vls-no-grad there: place_position_no_grad.yaml).
# Same scenes (seeds 1000+), preset, VLM and policy as place_main.yaml. Cells run in the order
# listed, so a sweep cut short has the FK and RBF ablations first and the slow no-MCMC cell last.
#   vls eval --suite experiments/002-place-cube/place_position_ablations.yaml --workers 2 --out outputs/steering_eval/place_position_ablations
name: place_position_ablations
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position]
methods: [vls-no-fk, vls-no-rbf, vls-no-hold, vls-fixed-lambda, vls-single-threshold, vls-no-mcmc]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0", "steering.precondition=none"]
