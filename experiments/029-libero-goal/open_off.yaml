# Tuning pair for controller.open_until_m (session 4): libero_goal_swap goals 1 and 8, init states
# 20-22 (not the eval's 10-14 nor the demos' 0-9), vls, the libero preset as it is, the pair of open_on.yaml.
#   MUJOCO_GL=egl vls eval --suite experiments/029-libero-goal/open_off.yaml --workers 1 \
#       --out experiments/029-libero-goal/eval_open_off
#   python experiments/030-latency/paired.py experiments/029-libero-goal/eval_open_off experiments/029-libero-goal/eval_open_on
name: open_off
tasks:
  - {task: libero_goal/1, instructions: ["put the bowl on the stove"]}
  - {task: libero_goal/8, instructions: ["put the bowl on the plate"]}
perturbations: [swap]
methods: [vls]
policies: [diffusion]
episodes: 3
seed: 20
overrides: []
