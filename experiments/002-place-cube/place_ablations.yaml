# issue 6: the ablations on place_cube in distribution. Same scenes (seeds 1000+), preset, VLM
# and policy as place_main.yaml. `vls-no-hold` is full VLS without steering.grasp_hold (the
# paper's method, which leaves the gripper to the frozen policy); the others are the switches of
# vls/steering/methods.py. Cells run in the order listed, so a sweep cut short has the
# gradient, FK and RBF ablations first.
#   vls eval --suite experiments/002-place-cube/place_ablations.yaml --workers 2 --out outputs/steering_eval/place_ablations
name: place_ablations
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none]
methods: [vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-hold, vls-no-mcmc, vls-fixed-lambda, vls-single-threshold]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0", "steering.precondition=none"]
