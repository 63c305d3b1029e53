# issue 6: full VLS on place_cube after the grasp program's horizontal weighting
# (rewards/vlm/mock.py, funnel_xy_weight), on the seeds of place_main (1000+), tabletop preset,
# mock VLM. Compare with the vls row of place_main (outputs/steering_eval/place_reopen).
#   vls eval --suite experiments/004-grasp-funnel/place_xy_weight.yaml --workers 2 --out outputs/steering_eval/place_xy_weight
name: place_xy_weight
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position, distractor, none, swap]
methods: [vls]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0", "steering.precondition=none"]
