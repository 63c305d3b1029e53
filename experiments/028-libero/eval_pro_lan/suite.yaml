tasks:
- task: libero_spatial/0
  instructions:
  - lift the black bowl between the plate and ramekin and set it on the plate
- task: libero_spatial/1
  instructions:
  - take black bowl next to ramekin and place on plate
- task: libero_spatial/2
  instructions:
  - lift the black bowl from the table center and put it on the plate
- task: libero_spatial/3
  instructions:
  - lift black bowl from cookie box and put it on plate
- task: libero_spatial/4
  instructions:
  - take the black bowl from the top drawer and put it on plate
- task: libero_spatial/5
  instructions:
  - grab black bowl on ramekin and set it on plate
- task: libero_spatial/6
  instructions:
  - grab the black bowl beside the cookie box and set it on plate
- task: libero_spatial/7
  instructions:
  - lift bowl from stove and set on plate
- task: libero_spatial/8
  instructions:
  - pick the bowl beside the plate and put it on plate
- task: libero_spatial/9
  instructions:
  - lift bowl from cabinet and put on plate
perturbations:
- lan
methods:
- base
- vls
policies:
- diffusion
episodes: 3
seed: 10
overrides: []
save_episodes: false
name: suite_pro_lan
