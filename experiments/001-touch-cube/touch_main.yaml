# issue 6, measured in the task world: base vs full VLS on touch_cube (seeds 1000+, disjoint
# from the tuning seeds 0-37), tabletop steering preset, mock VLM; policy = checkpoints/diffusion_touch_cube
# (model.safetensors sha256 7a19e566...).
name: touch_main
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [none, position, distractor, swap]
methods: [base, vls]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0", "steering.precondition=none"]
