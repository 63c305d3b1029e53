# The flow policy (flow_libero_spatial) on libero_spatial_swap, tuning tasks 0-4, base vs vls,
# init states 10-14 (paired with suite_heldout.yaml's first five diffusion episodes).
#
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/suite_flow.yaml --workers 2 \
#       --out experiments/028-libero/eval_flow
name: libero_spatial_swap_flow
tasks:
  - {task: libero_spatial/0, instructions: ["pick up the black bowl between the plate and the ramekin and place it on the plate"]}
  - {task: libero_spatial/1, instructions: ["pick up the black bowl next to the ramekin and place it on the plate"]}
  - {task: libero_spatial/2, instructions: ["pick up the black bowl from table center and place it on the plate"]}
  - {task: libero_spatial/3, instructions: ["pick up the black bowl on the cookie box and place it on the plate"]}
  - {task: libero_spatial/4, instructions: ["pick up the black bowl in the top drawer of the wooden cabinet and place it on the plate"]}
perturbations: [swap]
methods: [base, vls]
policies: [flow]
episodes: 5
seed: 10
overrides: []
