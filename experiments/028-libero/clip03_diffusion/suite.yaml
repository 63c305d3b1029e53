# The guidance bound that the flow policy's tuning cells chose (RMS 0.3 per element, epsilon
# units; ../flow_noise/clip03.yaml), on the diffusion policy's tuning cells: libero_spatial(_swap)
# tasks 0-4, init states 30-33, vls; the pair of ../x0clip/clip_eps.yaml (the preset, 16/40).
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/clip03_diffusion/suite.yaml --workers 2 \
#       --out experiments/028-libero/clip03_diffusion/eval
#   python experiments/030-latency/paired.py experiments/028-libero/x0clip/eval_eps experiments/028-libero/clip03_diffusion/eval
name: clip03_diffusion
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
overrides: ["steering.guidance_clip=0.3"]
