# Tuning cells for the guidance bound (session 5): libero_spatial(_swap) tasks 0-4, init states
# 30-33, vls, the libero preset as it is (guidance_clip 1: the correction's RMS in epsilon units),
# the pair of clip_x0.yaml.
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/x0clip/clip_eps.yaml --workers 1 \
#       --out experiments/028-libero/x0clip/eval_eps
#   python experiments/030-latency/paired.py experiments/028-libero/x0clip/eval_eps experiments/028-libero/x0clip/eval_x0
name: clip_eps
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
overrides: []
