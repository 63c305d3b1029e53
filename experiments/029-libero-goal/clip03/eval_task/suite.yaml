tasks:
- task: libero_goal_task/0
  instructions:
  - open the bottom drawer of the cabinet
- task: libero_goal_task/1
  instructions:
  - put the plate on the stove
- task: libero_goal_task/2
  instructions:
  - put the wine bottle in the bowl
- task: libero_goal_task/3
  instructions:
  - open the top layer of the drawer and put the cream cheese inside
- task: libero_goal_task/4
  instructions:
  - put the plate on the top of the drawer
- task: libero_goal_task/5
  instructions:
  - push the cream cheese to the front of the stove
- task: libero_goal_task/6
  instructions:
  - put the wine bottle in the bowl
- task: libero_goal_task/7
  instructions:
  - turn off the stove
- task: libero_goal_task/8
  instructions:
  - put the wine bottle on the plate
- task: libero_goal_task/9
  instructions:
  - put the cream cheese on the rack
perturbations:
- none
methods:
- base
- vls
policies:
- diffusion
episodes: 3
seed: 10
overrides: []
save_episodes: false
name: libero_goal_task_session6
