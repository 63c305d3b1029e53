# issue 6: does place_cube need the gradient away from the demos? vls-no-grad (FK resampling
# and reward-based selection, no guidance) under `position`, beside place_main.yaml's cells.
# Same scenes (seeds 1000+), preset, VLM and policy.
#   vls eval --suite experiments/002-place-cube/place_position_no_grad.yaml --workers 2 --out outputs/steering_eval/place_ablations
name: place_position_no_grad
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position]
methods: [vls-no-grad]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0", "steering.precondition=none"]
