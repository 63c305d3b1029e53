# Tuning cells: libero_spatial(_swap) tasks 0-4 only, init states 30-34.
# What the libero preset was tuned on (never tasks 5-9, never the reported init states).
#
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/suite_tune.yaml --workers 2 \
#       --out experiments/028-libero/tune
#
# Episode i of a cell starts from the benchmark's official init state seed + i (init states 30-34; the
# demos were recorded from init states 0-9). `swap` is LIBERO-PRO's libero_spatial_swap: the
# same goal (akita_black_bowl_1 on plate_1) and instruction, the objects moved.
name: libero_spatial_tune
tasks:
  - {task: libero_spatial/0, instructions: ["pick up the black bowl between the plate and the ramekin and place it on the plate"]}
  - {task: libero_spatial/1, instructions: ["pick up the black bowl next to the ramekin and place it on the plate"]}
  - {task: libero_spatial/2, instructions: ["pick up the black bowl from table center and place it on the plate"]}
  - {task: libero_spatial/3, instructions: ["pick up the black bowl on the cookie box and place it on the plate"]}
  - {task: libero_spatial/4, instructions: ["pick up the black bowl in the top drawer of the wooden cabinet and place it on the plate"]}
perturbations: [swap]
methods: [base, vls]
policies: [diffusion]
episodes: 5
seed: 30
overrides: []
