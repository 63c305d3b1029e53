# Overlapped execution (RunConfig.overlap_steps = 0; 0 = sequential, today's default), paired by
# seed with the other overlap_d*.yaml: vls on touch_cube and place_cube, none and position,
# diffusion policy, seeds 1000-1004.
#   vls eval --suite experiments/030-latency/overlap_d0.yaml --workers 2 --out outputs/overlap_d0
name: overlap_d0
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none, position]
methods: [vls]
policies: [diffusion]
episodes: 5
seed: 1000
overrides: ["overlap_steps=0"]
