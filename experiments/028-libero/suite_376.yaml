# The same cells as suite_heldout.yaml, run with the policies retrained on 376 demos (session 3).
# libero_spatial / libero_spatial_swap: base vs VLS, every task (tasks 5-9 held out).
# Reported per task, with tasks 0-4 (tuning) and 5-9 (held out) summarized apart.
#
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/suite_376.yaml --workers 2 \
#       --out experiments/028-libero/eval_spatial_376
#
# Episode i of a cell starts from the benchmark's official init state seed + i (init states 10-19; the 376
# demos were recorded from init states 0-9 and 20-49). `swap` is LIBERO-PRO's libero_spatial_swap: the
# same goal (akita_black_bowl_1 on plate_1) and instruction, the objects moved.
name: libero_spatial_376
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
policies: [diffusion]
episodes: 10
seed: 10
overrides: []
