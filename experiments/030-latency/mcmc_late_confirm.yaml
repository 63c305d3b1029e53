# The candidate from mcmc_schedule*.yaml, M = 4 on the last 20% of the denoising steps only
# (vls-mcmc-late, 16 network passes per chunk against the default's 40), against the default,
# paired by seed on the cell where MCMC matters (place_cube under position: vls-no-mcmc lost 20
# of 50 there) and on touch_cube under position. Episodes 0-3 of place_cube come from the first
# two suites (copied into this sweep's store, same fingerprints).
#   vls eval --suite experiments/030-latency/mcmc_late_confirm.yaml --workers 1 \
#       --out outputs/030-confirm
name: mcmc-late-confirm
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position]
methods: [vls, vls-mcmc-late]
policies: [diffusion]
episodes: 10
seed: 1000
overrides: []
