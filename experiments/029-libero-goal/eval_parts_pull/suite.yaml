tasks:
- task: libero_goal/0
  instructions:
  - open the middle drawer of the cabinet
- task: libero_goal/7
  instructions:
  - turn on the stove
- task: libero_goal/3
  instructions:
  - open the top drawer and put the bowl inside
- task: libero_goal/5
  instructions:
  - push the plate to the front of the stove
perturbations:
- none
methods:
- vls
policies:
- diffusion
episodes: 2
seed: 10
overrides: []
save_episodes: false
name: libero_goal_parts
