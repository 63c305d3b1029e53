# More paired cells for vls-mcmc-late (M = 4 on the last 20% of the steps) against the schedule
# of before (vls-mcmc-all, M = 4 on every step): touch_cube none.
#   vls eval --suite experiments/030-latency/mcmc_late_more.yaml --workers 1 \
#       --out outputs/030-confirm-more
name: mcmc-late-more
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [none]
methods: [vls-mcmc-all, vls-mcmc-late]
policies: [diffusion]
episodes: 10
seed: 1000
overrides: []
