tasks:
- task: libero_goal/0
  instructions:
  - open the middle drawer of the cabinet
- task: libero_goal/3
  instructions:
  - open the top drawer and put the bowl inside
perturbations:
- none
methods:
- vls
policies:
- diffusion
episodes: 5
seed: 20
overrides:
- controller.open_until_m=0.03
save_episodes: false
name: goal_object_gates_open
