# issue 30: the companion methods beside base and vls on touch_cube (diffusion policy, defaults),
# 10 episodes per cell on seeds 1000+ (disjoint from the demos: seeds 0-499, the heads' 0-199).
#   vls eval --suite experiments/040-companion-methods/touch.yaml --workers 2 --out outputs/methods_eval/touch
name: companion_touch
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [none]
methods: [base, vls, gpc, gpc-vls, hybrid, hybrid-vls, fm-steer, vls-fm-select, resvla, resvla-vls]
policies: [diffusion]
episodes: 10
seed: 1000
overrides: ["preset=tabletop"]
