# Tuning cells for the absolute progress gate (session 4): libero_spatial(_swap) tasks 0-4, init
# states 30-33, vls, with the absolute 2 cm gate on progress (controller.done_within_m 0.02).
#   MUJOCO_GL=egl vls eval --suite experiments/028-libero/gate/gate_on.yaml --workers 1 \
#       --out experiments/028-libero/gate/eval_on
#   python experiments/030-latency/paired.py experiments/028-libero/gate/eval_off experiments/028-libero/gate/eval_on
name: gate_on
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
overrides: ["controller.done_within_m=0.02"]
