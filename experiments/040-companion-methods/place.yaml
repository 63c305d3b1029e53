# issue 30: the companion methods beside base and vls on place_cube (diffusion policy, defaults),
# 10 episodes per cell on seeds 1000+ (disjoint from the demos: seeds 20000+).
#   vls eval --suite experiments/040-companion-methods/place.yaml --workers 2 --out outputs/methods_eval/place
name: companion_place
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none]
methods: [base, vls, gpc, gpc-vls, hybrid, hybrid-vls, fm-steer, vls-fm-select, resvla, resvla-vls]
policies: [diffusion]
episodes: 10
seed: 1000
overrides: ["preset=tabletop"]
