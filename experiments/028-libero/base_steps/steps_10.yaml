# Base policy alone, in distribution, tuning cells (libero_spatial tasks 0-4, init 30-37), with
# 10 DDIM steps (the libero preset: 10; the checkpoint's own num_inference_steps: 20).
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/base_steps/steps_10.yaml --workers 1 --out experiments/028-libero/base_steps/eval_10
name: base_steps_10
tasks:
  - {task: libero_spatial/0, instructions: ["pick up the black bowl between the plate and the ramekin and place it on the plate"]}
  - {task: libero_spatial/1, instructions: ["pick up the black bowl next to the ramekin and place it on the plate"]}
  - {task: libero_spatial/2, instructions: ["pick up the black bowl from table center and place it on the plate"]}
  - {task: libero_spatial/3, instructions: ["pick up the black bowl on the cookie box and place it on the plate"]}
  - {task: libero_spatial/4, instructions: ["pick up the black bowl in the top drawer of the wooden cabinet and place it on the plate"]}
perturbations: [none]
methods: [base]
policies: [diffusion]
episodes: 8
seed: 30
overrides: ["steering.num_steps=10"]
