# Which denoising steps need the M = 4 MCMC updates of the diffusion default? Paired by seed:
# the default vls (M = 4 on all 10 steps, 40 network passes per chunk) against M = 4 on the first
# 20% of the steps (vls-mcmc-early, 16 passes) and on the first step only (vls-mcmc-first, 13).
# The flow policies run M = 1 by default, so a window on MCMC changes nothing for them.
#   vls eval --suite experiments/030-latency/mcmc_schedule.yaml --workers 1 \
#       --out outputs/030-mcmc-schedule
name: mcmc-schedule
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position]
methods: [vls, vls-mcmc-early, vls-mcmc-first]
policies: [diffusion]
episodes: 10
seed: 1000
overrides: []
