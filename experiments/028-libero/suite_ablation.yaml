# libero_spatial_swap: VLS without gradient guidance (FK resampling and best-of-B selection by the
# reward only) beside the held-out suite's base and vls cells, 5 official init states per task
# (10-14, paired with the first five of suite_heldout.yaml), every task (5-9 held out).
#
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/suite_ablation.yaml --workers 2 \
#       --out experiments/028-libero/eval_ablation
name: libero_spatial_swap_ablation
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
perturbations: [swap]
methods: [vls-no-grad]
policies: [diffusion]
episodes: 5
seed: 10
overrides: []
