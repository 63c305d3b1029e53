# Gates sized by the object (session 6) on the drawer goals: the front grasp of a handle moves in
# once the hand is within what the open hand still closes around (3.6 cm for a 7.8 x 0.8 cm bar,
# not a fixed 2 cm), with the empty gripper kept open until there (controller.open_until_m 0.03).
# libero_goal goals 0 and 3, init states 20-24, vls; the pair of ../done_gate/open_on.yaml (0/10).
#   MUJOCO_GL=egl vls eval --suite experiments/029-libero-goal/object_gates/open_on.yaml --workers 2 \
#       --out experiments/029-libero-goal/object_gates/eval_open
#   python experiments/030-latency/paired.py experiments/029-libero-goal/done_gate/eval_open experiments/029-libero-goal/object_gates/eval_open
name: goal_object_gates_open
tasks:
  - {task: libero_goal/0, instructions: ["open the middle drawer of the cabinet"]}
  - {task: libero_goal/3, instructions: ["open the top drawer and put the bowl inside"]}
perturbations: [none]
methods: [vls]
policies: [diffusion]
episodes: 5
seed: 20
overrides: ["controller.open_until_m=0.03"]
