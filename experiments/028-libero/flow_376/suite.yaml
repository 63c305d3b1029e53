# The flow policy retrained on the 376 demos (session 6; it was on session 2's 91 until now):
# libero_spatial and libero_spatial_swap, every task, base vs vls, official init states 10-14
# (the demos used 0-9 and 20-49). Pairs with eval_spatial_s5's first five episodes of each
# diffusion cell, and with eval_flow (session 2's flow policy, swap tasks 0-4, the same init states).
#
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/flow_376/suite.yaml --workers 2 \
#       --out experiments/028-libero/flow_376/eval
name: libero_spatial_flow_376
tasks:
  - {task: libero_spatial/0, instructions: ["pick up the black bowl between the plate and the ramekin and place it on the plate"]}
  - {task: libero_spatial/1, instructions: ["pick up the black bowl next to the ramekin and place it on the plate"]}
  - {task: libero_spatial/2, instructions: ["pick up the black bowl from table center and place it on the plate"]}
  - {task: libero_spatial/3, instructions: ["pick up the black bowl on the cookie box and place it on the plate"]}
  - {task: libero_spatial/4, instructions: ["pick up the black bowl in the top drawer of the wooden cabinet and place it on the plate"]}
  - {task: libero_spatial/5, instructions: ["pick up the black bowl on the ramekin and place it on the plate"]}
  - {task: libero_spatial/6, instructions: ["pick up the black bowl next to the cookie box and place it on the plate"]}
  - {task: libero_spatial/7, instructions: ["pick up the black bowl on the stove and place it on the plate"]}
  - {task: libero_spatial/8, instructions: ["pick up the black bowl next to the plate and place it on the plate"]}
  - {task: libero_spatial/9, instructions: ["pick up the black bowl on the wooden cabinet and place it on the plate"]}
perturbations: [none, swap]
methods: [base, vls]
policies: [flow]
episodes: 5
seed: 10
overrides: []
