# The libero preset's new guidance bound (0.3, session 6; chosen on libero_spatial, experiment 028)
# on libero_goal_swap: every goal, vls, diffusion, official init states 10-14. Pairs
# with session 4's eval_goal (the same cells under the old bound of 1).
#
#   MUJOCO_GL=egl vls eval --suite experiments/029-libero-goal/clip03/swap.yaml --workers 2 \
#       --out experiments/029-libero-goal/clip03/eval_swap
#   python experiments/030-latency/paired.py experiments/029-libero-goal/eval_goal experiments/029-libero-goal/clip03/eval_swap vls vls
name: libero_goal_swap_clip03
tasks:
  - {task: libero_goal/0, instructions: ["open the middle drawer of the cabinet"]}
  - {task: libero_goal/1, instructions: ["put the bowl on the stove"]}
  - {task: libero_goal/2, instructions: ["put the wine bottle on top of the cabinet"]}
  - {task: libero_goal/3, instructions: ["open the top drawer and put the bowl inside"]}
  - {task: libero_goal/4, instructions: ["put the bowl on top of the cabinet"]}
  - {task: libero_goal/5, instructions: ["push the plate to the front of the stove"]}
  - {task: libero_goal/6, instructions: ["put the cream cheese in the bowl"]}
  - {task: libero_goal/7, instructions: ["turn on the stove"]}
  - {task: libero_goal/8, instructions: ["put the bowl on the plate"]}
  - {task: libero_goal/9, instructions: ["put the wine bottle on the rack"]}
perturbations: [swap]
methods: [vls]
policies: [diffusion]
episodes: 5
seed: 10
overrides: []
