tasks:
- task: libero_goal/0
  instructions:
  - open the middle drawer of the cabinet
- task: libero_goal/1
  instructions:
  - put the bowl on the stove
- task: libero_goal/2
  instructions:
  - put the wine bottle on top of the cabinet
- task: libero_goal/3
  instructions:
  - open the top drawer and put the bowl inside
- task: libero_goal/4
  instructions:
  - put the bowl on top of the cabinet
- task: libero_goal/5
  instructions:
  - push the plate to the front of the stove
- task: libero_goal/6
  instructions:
  - put the cream cheese in the bowl
- task: libero_goal/7
  instructions:
  - turn on the stove
- task: libero_goal/8
  instructions:
  - put the bowl on the plate
- task: libero_goal/9
  instructions:
  - put the wine bottle on the rack
perturbations:
- swap
methods:
- vls
policies:
- diffusion
episodes: 5
seed: 10
overrides: []
save_episodes: false
name: libero_goal_swap_clip03
