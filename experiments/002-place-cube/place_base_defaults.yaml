# issue 6: the frozen diffusion place policy alone (`base`) with the runner's current defaults,
# the joint-speed limit included (place_main.yaml pins max_joint_step=0), in the four
# conditions; paired by seed with retry.yaml and the *_retry ablations.
#   vls eval --suite experiments/002-place-cube/place_base_defaults.yaml --workers 2 --out outputs/steering_eval/base_place
name: place_base_defaults
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position, distractor, swap, none]
methods: [base]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
