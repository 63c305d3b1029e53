# LIBERO-PRO libero_spatial_object: the same layouts and instructions as libero_spatial, other
# object assets (black_bowl for akita_black_bowl, a yellow plate for the plate). base vs VLS,
# diffusion, every task.
#
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/suite_pro_object.yaml --workers 2 \
#       --out experiments/028-libero/eval_pro_object
#
# Episode i of a cell starts from the benchmark's official init state seed + i (init states 10-12:
# three per task, not the ten of suite_376.yaml, to fit one session's two cores). Tasks 5-9 are
# held out; nothing was tuned on either variant.
name: suite_pro_object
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
perturbations: [object]
methods: [base, vls]
policies: [diffusion]
episodes: 3
seed: 10
overrides: []
