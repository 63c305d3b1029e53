# issue 30: ResVLA beside base and vls under the out-of-distribution perturbations of touch_cube,
# 5 episodes per cell (CPU budget), seeds 1000-1004, paired with touch.yaml's first five.
#   vls eval --suite experiments/040-companion-methods/touch_resvla_ood.yaml --workers 2 --out outputs/methods_eval/touch
name: companion_touch_resvla_ood
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position, swap]
methods: [base, resvla, vls, resvla-vls]
policies: [diffusion]
episodes: 5
seed: 1000
overrides: ["preset=tabletop"]
