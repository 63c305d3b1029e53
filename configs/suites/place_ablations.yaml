# issue 6: what the grasp hold buys on place_cube. Same scenes (seeds 1000+), preset, VLM and
# policy as place_main.yaml; `vls-no-hold` is full VLS without steering.grasp_hold, i.e. the
# paper's method, which leaves the gripper to the frozen policy.
#   vls eval --suite configs/suites/place_ablations.yaml --workers 2 --out outputs/steering_eval/place_ablations
name: place_ablations
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none, swap, position]
methods: [vls-no-hold]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
