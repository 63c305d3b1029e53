tasks:
- task: libero_goal/0
  instructions:
  - open the middle drawer of the cabinet
- task: libero_goal/1
  instructions:
  - put the bowl on the stove
- task: libero_goal/3
  instructions:
  - open the top drawer and put the bowl inside
- task: libero_goal/8
  instructions:
  - put the bowl on the plate
perturbations:
- none
methods:
- vls-fixed-lambda
- vls-single-threshold
policies:
- diffusion
episodes: 5
seed: 10
overrides: []
save_episodes: false
name: libero_goal_ablation_session4
