# Tuning cells for the flow policy (session 6): libero_spatial(_swap) tasks 0-4, init states
# 30-33, flow_libero_spatial (376 demos). Without the gradient (vls-no-grad) the in-distribution
# loss goes away (parts.yaml); this suite: the guidance correction bounded at RMS 0.3 per element
# (epsilon units) instead of the preset's 1, so the prior keeps more of each step, and the preset
# beside it under swap (preset.yaml ran in distribution only).
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/flow_noise/clip03.yaml --workers 2 \
#       --out experiments/028-libero/flow_noise/eval_clip03
name: flow_clip03
tasks:
  - {task: libero_spatial/0, instructions: ["pick up the black bowl between the plate and the ramekin and place it on the plate"]}
  - {task: libero_spatial/1, instructions: ["pick up the black bowl next to the ramekin and place it on the plate"]}
  - {task: libero_spatial/2, instructions: ["pick up the black bowl from table center and place it on the plate"]}
  - {task: libero_spatial/3, instructions: ["pick up the black bowl on the cookie box and place it on the plate"]}
  - {task: libero_spatial/4, instructions: ["pick up the black bowl in the top drawer of the wooden cabinet and place it on the plate"]}
perturbations: [none, swap]
methods: [vls]
policies: [flow]
episodes: 4
seed: 30
overrides: ["steering.guidance_clip=0.3"]
