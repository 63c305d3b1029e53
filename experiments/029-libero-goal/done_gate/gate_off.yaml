# Tuning cells for completion by distance on the drawer goals (session 5): libero_goal goals 0
# and 3 (the two drawer openings), init states 20-24, vls, the libero preset as it is; the pair
# of gate_on.yaml.
#   MUJOCO_GL=egl vls eval --suite experiments/029-libero-goal/done_gate/gate_off.yaml --workers 1 \
#       --out experiments/029-libero-goal/done_gate/eval_off
#   python experiments/030-latency/paired.py experiments/029-libero-goal/done_gate/eval_off experiments/029-libero-goal/done_gate/eval_on
name: goal_gate_off
tasks:
  - {task: libero_goal/0, instructions: ["open the middle drawer of the cabinet"]}
  - {task: libero_goal/3, instructions: ["open the top drawer and put the bowl inside"]}
perturbations: [none]
methods: [vls]
policies: [diffusion]
episodes: 5
seed: 20
overrides: []
