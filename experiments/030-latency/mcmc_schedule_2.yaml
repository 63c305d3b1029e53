# Follow-up to mcmc_schedule.yaml (where M = 4 on the first 20% of steps placed 0 / 4 and on the
# first step 2 / 4 against the default's 3 / 4): M = 4 on the last 20% instead (vls-mcmc-late,
# 16 network passes, the cost of vls-mcmc-early), and M = 2 on every step (vls-mcmc-2, 20).
#   vls eval --suite experiments/030-latency/mcmc_schedule_2.yaml --workers 1 \
#       --out outputs/030-mcmc-schedule-2
name: mcmc-schedule-2
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position]
methods: [vls-mcmc-late, vls-mcmc-2]
policies: [diffusion]
episodes: 4
seed: 1000
overrides: []
