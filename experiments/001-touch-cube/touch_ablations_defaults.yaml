# issue 6: `base`, the touch_cube sampler ablations and the controller ablations with the
# defaults as retry.yaml runs them (the front and wrist cameras fused), all four conditions,
# diffusion policy; paired by seed with retry.yaml's touch `vls` row.
#   vls eval --suite experiments/001-touch-cube/touch_ablations_defaults.yaml --workers 2 --out outputs/steering_eval/touch_ablations_defaults
name: touch_ablations_defaults
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position, distractor, swap, none]
methods: [base, vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-mcmc, vls-fixed-lambda, vls-single-threshold]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
