# vls-mcmc-late against vls-mcmc-all (the schedule of before) on place_cube under `distractor`,
# paired by seed; run with 5 episodes, then --episodes 10 (the first 5 reused).
#   vls eval --suite experiments/030-latency/mcmc_late_distractor.yaml --workers 1 \
#       --out outputs/030-confirm-distractor
name: mcmc-late-distractor
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [distractor]
methods: [vls-mcmc-all, vls-mcmc-late]
policies: [diffusion]
episodes: 5
seed: 1000
overrides: []
