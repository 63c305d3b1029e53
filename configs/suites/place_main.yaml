# issue 6, measured in the task world: base vs full VLS on place_cube (seeds 1000+), tabletop
# steering preset, mock VLM (stage 1 grasp the cube, stage 2 carry it over the plate and lower),
# policy = checkpoints/diffusion_place_cube (model.safetensors sha256 c146f26c..., trained on
# one-wrist-mode DART data). Episodes run up to 200 control steps.
#   vls eval --suite configs/suites/place_main.yaml --workers 2 --out outputs/steering_eval/place_main
name: place_main
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none, position, distractor, swap]
methods: [base, vls]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
