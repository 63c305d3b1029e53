# issue 30: every companion method beside base and vls on place_cube under the three
# out-of-distribution conditions (position, distractor, swap), diffusion policy, defaults.
# 3 episodes per cell (the CPU budget left in the session of 2026-12-19), seeds 1000-1002,
# paired with place.yaml's first three (in distribution).
#   vls eval --suite experiments/040-companion-methods/place_conditions.yaml --workers 2 \
#       --out outputs/methods_eval/place_conditions
name: companion_place_conditions
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position, distractor, swap]
methods: [base, vls, gpc, gpc-vls, hybrid, hybrid-vls, fm-steer, vls-fm-select, resvla, resvla-vls]
policies: [diffusion]
episodes: 3
seed: 1000
overrides: ["preset=tabletop"]
