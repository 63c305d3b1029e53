tasks:
- task: libero_goal/1
  instructions:
  - put the bowl on the stove
- task: libero_goal/8
  instructions:
  - put the bowl on the plate
perturbations:
- swap
methods:
- vls
policies:
- diffusion
episodes: 3
seed: 20
overrides:
- controller.open_until_m=0.03
save_episodes: false
name: open_on
