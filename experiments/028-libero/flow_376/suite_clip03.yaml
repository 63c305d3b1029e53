# The flow policy on 376 demos, vls with the guidance correction bounded at RMS 0.3 per element
# (epsilon units; the preset: 1), chosen on the tuning cells (../flow_noise/clip03.yaml). The same
# held-out cells and init states (10-14) as suite.yaml, whose base and vls episodes it pairs with.
#
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/flow_376/suite_clip03.yaml --workers 2 \
#       --out experiments/028-libero/flow_376/eval_clip03
#   python experiments/030-latency/paired.py experiments/028-libero/flow_376/eval experiments/028-libero/flow_376/eval_clip03 vls vls
name: libero_spatial_flow_376_clip03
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
policies: [flow]
episodes: 5
seed: 10
overrides: ["steering.guidance_clip=0.3"]
