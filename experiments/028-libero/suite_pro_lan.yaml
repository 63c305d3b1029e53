# LIBERO-PRO libero_spatial_lan: the same scenes and goals as libero_spatial, instructions
# reworded (each task's BDDL :language line, which `vls run` says when given no --instruction).
# base vs VLS, diffusion, every task.
#
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/suite_pro_lan.yaml --workers 2 \
#       --out experiments/028-libero/eval_pro_lan
#
# Episode i of a cell starts from the benchmark's official init state seed + i (init states 10-12:
# three per task, not the ten of suite_376.yaml, to fit one session's two cores). Tasks 5-9 are
# held out; nothing was tuned on either variant.
name: suite_pro_lan
tasks:
  - {task: libero_spatial/0, instructions: ["lift the black bowl between the plate and ramekin and set it on the plate"]}
  - {task: libero_spatial/1, instructions: ["take black bowl next to ramekin and place on plate"]}
  - {task: libero_spatial/2, instructions: ["lift the black bowl from the table center and put it on the plate"]}
  - {task: libero_spatial/3, instructions: ["lift black bowl from cookie box and put it on plate"]}
  - {task: libero_spatial/4, instructions: ["take the black bowl from the top drawer and put it on plate"]}
  - {task: libero_spatial/5, instructions: ["grab black bowl on ramekin and set it on plate"]}
  - {task: libero_spatial/6, instructions: ["grab the black bowl beside the cookie box and set it on plate"]}
  - {task: libero_spatial/7, instructions: ["lift bowl from stove and set on plate"]}
  - {task: libero_spatial/8, instructions: ["pick the bowl beside the plate and put it on plate"]}
  - {task: libero_spatial/9, instructions: ["lift bowl from cabinet and put on plate"]}
perturbations: [lan]
methods: [base, vls]
policies: [diffusion]
episodes: 3
seed: 10
overrides: []
