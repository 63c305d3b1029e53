# issue 6: the place_cube ablations under `position` with the grasp program's horizontal
# weighting (rewards/vlm/mock.py, funnel_xy_weight); full VLS with it: place_xy_weight.yaml.
# Same scenes (seeds 1000+), preset, VLM and policy as place_main.yaml. Cells run in the order
# listed: the gradient first, then FK and RBF.
#   vls eval --suite experiments/004-grasp-funnel/place_xy_position_ablations.yaml --workers 2 --out outputs/steering_eval/place_xy_position_ablations
name: place_xy_position_ablations
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position]
methods: [vls-no-grad, vls-no-fk, vls-no-rbf]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0", "steering.precondition=none"]
