# issue 6: MCMC updates per denoising step for the flow place policy (the paper: M = 1 for flow),
# with the defaults of gripper_bound.yaml otherwise (before the retry defaults of retry.yaml);
# run once per M, each into its own folder:
#   vls eval --suite experiments/009-flow-policies/flow_mcmc.yaml --workers 2 --set steering.mcmc_steps=4 --out outputs/steering_eval/flow_mcmc_4
# Measured with M = 4 (stopped after two cells): position 34/50 (68%, against 37/50 with M = 1),
# distractor 19 of the first 29. Pinned to the perception and retry of that time.
name: flow_mcmc
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position, distractor, swap, none]
methods: [vls]
policies: [flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "perception.cameras=[front]", "open_on_retry=false", "reperceive_on_retry=false", "steering.flow_noise=0.5"]
