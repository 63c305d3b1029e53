# Tuning cells with wider sub-goal gates (session 5; a worktree with FUNNEL_M 0.04 and PLACE_FUNNEL_M 0.06 in
# rewards/vlm/spec.py instead of 0.02 / 0.03): the pair of ../x0clip/clip_eps.yaml.
name: wide_gates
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
