# Tuning cells for an empty gripper kept open on the drawer goals (session 5): libero_goal goals 0
# and 3, init states 20-24, vls, controller.open_until_m 0.03 (traced: the play policy closes its
# empty gripper within the first chunks and never opens it, so no grasp event ever comes); the
# pair of gate_off.yaml.
#   MUJOCO_GL=egl vls eval --suite experiments/029-libero-goal/done_gate/open_on.yaml --workers 1 \
#       --out experiments/029-libero-goal/done_gate/eval_open
#   python experiments/030-latency/paired.py experiments/029-libero-goal/done_gate/eval_off experiments/029-libero-goal/done_gate/eval_open
name: goal_open_on
tasks:
  - {task: libero_goal/0, instructions: ["open the middle drawer of the cabinet"]}
  - {task: libero_goal/3, instructions: ["open the top drawer and put the bowl inside"]}
perturbations: [none]
methods: [vls]
policies: [diffusion]
episodes: 5
seed: 20
overrides: ["controller.open_until_m=0.03"]
