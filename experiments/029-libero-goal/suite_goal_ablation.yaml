# The controller's parts on four of libero_goal's multi-stage goals (grasp then place or pull; goal 3 has four
# stages), paired by seed with vls in eval_goal (same init states 10-14): a fixed lambda and a single
# switching threshold instead of the Schmitt trigger.
#   MUJOCO_GL=egl vls eval --suite experiments/029-libero-goal/suite_goal_ablation.yaml --workers 2 \
#       --out experiments/029-libero-goal/eval_goal_ablation
#   python experiments/030-latency/paired.py experiments/029-libero-goal/eval_goal experiments/029-libero-goal/eval_goal_ablation
name: libero_goal_ablation_session4
tasks:
  - {task: libero_goal/0, instructions: ["open the middle drawer of the cabinet"]}
  - {task: libero_goal/1, instructions: ["put the bowl on the stove"]}
  - {task: libero_goal/3, instructions: ["open the top drawer and put the bowl inside"]}
  - {task: libero_goal/8, instructions: ["put the bowl on the plate"]}
perturbations: [none]
methods: [vls-fixed-lambda, vls-single-threshold]
policies: [diffusion]
episodes: 5
seed: 10
overrides: []
