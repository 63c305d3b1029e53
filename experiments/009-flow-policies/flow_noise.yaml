# issue 6: the flow sampler's stochasticity (steering.flow_noise, the share of the forward
# posterior's noise re-drawn per step; 1 = the DDPM-like sampler, as eta = 1 for diffusion),
# flow policies, both tasks, all four conditions, with the retry defaults; run once per value:
#   vls eval --suite experiments/009-flow-policies/flow_noise.yaml --workers 2 --set steering.flow_noise=1.0 --out outputs/steering_eval/flow_noise_1
name: flow_noise
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position, distractor, swap, none]
methods: [vls]
policies: [flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
