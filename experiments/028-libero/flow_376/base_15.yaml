# The flow policy on 376 demos, base alone in distribution on official init states 15-19 (suite.yaml
# ran 10-14): with it, base in distribution is measured on ten init states per task, as the issue asks.
#
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/flow_376/base_15.yaml --workers 2 \
#       --out experiments/028-libero/flow_376/eval_base_15
name: libero_spatial_flow_376_base_15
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
perturbations: [none]
methods: [base]
policies: [flow]
episodes: 5
seed: 15
overrides: []
