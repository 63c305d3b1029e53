# issue 30: the companion methods beside base and vls on place_cube (diffusion policy, defaults),
# 10 episodes per cell on seeds 1000+ (disjoint from the demos: seeds 20000+).
#   vls eval --suite experiments/040-companion-methods/place.yaml --workers 2 --out outputs/methods_eval/place
name: companion_place
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none]
# not run for the CPU budget: gpc-vls (two U-Nets per step under VLS: ~6 min per episode at the
# evening's load), vls-fm-select; hybrid-vls as in touch.yaml
methods: [base, vls, gpc, hybrid, fm-steer, resvla, resvla-vls]
policies: [diffusion]
episodes: 10
seed: 1000
overrides: ["preset=tabletop"]
