# The diffusion policy's held-out cells under the libero preset with guidance_clip 0.3 (session 6):
# every task, libero_spatial and libero_spatial_swap, vls, official init states 10-14 (base is
# not steered, so eval_spatial_s5's base episodes stand). Pairs with eval_spatial_s5's first five
# episodes of each vls cell.
#
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/clip03_diffusion/heldout.yaml --workers 2 \
#       --out experiments/028-libero/clip03_diffusion/eval_heldout
#   python experiments/030-latency/paired.py experiments/028-libero/eval_spatial_s5 experiments/028-libero/clip03_diffusion/eval_heldout vls vls
# same goal (akita_black_bowl_1 on plate_1) and instruction, the objects moved.
name: libero_spatial_376_clip03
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
methods: [vls]
policies: [diffusion]
episodes: 5
seed: 10
overrides: []
