tasks:
- task: libero_spatial/0
  instructions:
  - pick up the black bowl between the plate and the ramekin and place it on the plate
- task: libero_spatial/1
  instructions:
  - pick up the black bowl next to the ramekin and place it on the plate
- task: libero_spatial/2
  instructions:
  - pick up the black bowl from table center and place it on the plate
- task: libero_spatial/3
  instructions:
  - pick up the black bowl on the cookie box and place it on the plate
- task: libero_spatial/4
  instructions:
  - pick up the black bowl in the top drawer of the wooden cabinet and place it on
    the plate
perturbations:
- swap
- none
methods:
- vls
policies:
- diffusion
episodes: 4
seed: 30
overrides:
- steering.guidance_clip=0.3
save_episodes: false
name: clip03_diffusion
