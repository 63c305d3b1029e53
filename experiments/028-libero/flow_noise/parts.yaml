# Tuning cells for the flow policy in distribution (session 6): libero_spatial tasks 0-4, init
# states 30-33, flow_libero_spatial (376 demos). The held-out run (../flow_376) had vls at 19/50
# against base 40/50 in distribution. This suite: which part of vls costs the successes: no gradient guidance, no grasp hold, and best-of-n (plain samples, the best by reward).
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/flow_noise/parts.yaml --workers 2 \
#       --out experiments/028-libero/flow_noise/eval_parts
#   python experiments/030-latency/paired.py experiments/028-libero/flow_noise/eval_preset experiments/028-libero/flow_noise/eval_parts base vls-no-grad
name: flow_parts
tasks:
  - {task: libero_spatial/0, instructions: ["pick up the black bowl between the plate and the ramekin and place it on the plate"]}
  - {task: libero_spatial/1, instructions: ["pick up the black bowl next to the ramekin and place it on the plate"]}
  - {task: libero_spatial/2, instructions: ["pick up the black bowl from table center and place it on the plate"]}
  - {task: libero_spatial/3, instructions: ["pick up the black bowl on the cookie box and place it on the plate"]}
  - {task: libero_spatial/4, instructions: ["pick up the black bowl in the top drawer of the wooden cabinet and place it on the plate"]}
perturbations: [none]
methods: [vls-no-grad, vls-no-hold, best-of-n]
policies: [flow]
episodes: 4
seed: 30
overrides: []
