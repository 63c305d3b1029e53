# issue 30: every companion method beside base and vls on touch_cube under the three
# out-of-distribution conditions (position, distractor, swap), diffusion policy, defaults.
# 3 episodes per cell (the CPU budget left in the session of 2026-12-19), seeds 1000-1002,
# paired with touch.yaml's first three (in distribution) and touch_resvla_ood.yaml's.
#   vls eval --suite experiments/040-companion-methods/touch_conditions.yaml --workers 2 \
#       --out outputs/methods_eval/touch_conditions
name: companion_touch_conditions
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position, distractor, swap]
methods: [base, vls, gpc, gpc-vls, hybrid, hybrid-vls, fm-steer, vls-fm-select, resvla, resvla-vls]
policies: [diffusion]
episodes: 3
seed: 1000
overrides: ["preset=tabletop"]
