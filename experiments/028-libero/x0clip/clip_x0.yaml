# Tuning cells for the guidance bound (session 5): libero_spatial(_swap) tasks 0-4, init states
# 30-33, vls, no epsilon-unit clip; instead each guided update may move the clean estimate by at most
# RMS 1.0 normalized action units (guidance_x0_clip), at every step alike; the pair of clip_eps.yaml.
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/x0clip/clip_x0.yaml --workers 1 \
#       --out experiments/028-libero/x0clip/eval_x0
#   python experiments/030-latency/paired.py experiments/028-libero/x0clip/eval_eps experiments/028-libero/x0clip/eval_x0
name: clip_x0
tasks:
  - {task: libero_spatial/0, instructions: ["pick up the black bowl between the plate and the ramekin and place it on the plate"]}
  - {task: libero_spatial/1, instructions: ["pick up the black bowl next to the ramekin and place it on the plate"]}
  - {task: libero_spatial/2, instructions: ["pick up the black bowl from table center and place it on the plate"]}
  - {task: libero_spatial/3, instructions: ["pick up the black bowl on the cookie box and place it on the plate"]}
  - {task: libero_spatial/4, instructions: ["pick up the black bowl in the top drawer of the wooden cabinet and place it on the plate"]}
perturbations: [swap, none]
methods: [vls]
policies: [diffusion]
episodes: 4
seed: 30
overrides: ["steering.guidance_clip=null", "steering.guidance_x0_clip=1.0"]
