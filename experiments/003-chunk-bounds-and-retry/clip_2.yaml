# issue 6: full VLS with the clean-estimate and output bounds at 2.0 instead of 1.5 (normalized
# units). The scripted expert's own joint targets reach 1.7-1.9 for cubes beside the robot
# (touch_cube, `position`, seeds 1007, 1025, 1028), which a bound of 1.5 rules out. Measured:
# touch 48/50 (default 43/50), place 40/50 (default 46/50); the preset keeps 1.5 (README).
#   vls eval --suite experiments/003-chunk-bounds-and-retry/clip_2.yaml --workers 2 --out outputs/steering_eval/clip_2
name: clip_2
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position]
methods: [vls]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "steering.clip_x0=2.0", "steering.clip_output=2.0"]
