# vls-mcmc-late against the default on place_cube without a perturbation (a product-suite cell),
# paired by seed, after mcmc_late_confirm.yaml.
#   vls eval --suite experiments/030-latency/mcmc_late_none.yaml --workers 1 \
#       --out outputs/030-confirm
name: mcmc-late-none
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none]
methods: [vls, vls-mcmc-late]
policies: [diffusion]
episodes: 10
seed: 1000
overrides: []
