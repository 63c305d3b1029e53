# Guidance and FK only on the last half of the denoising steps (window) against the default
# schedule (default), paired by seed: vls, diffusion, touch_cube and place_cube, all four conditions,
# seeds 1000-1009.
#   vls eval --suite experiments/030-latency/window_window_diffusion.yaml --workers 2 --out outputs/window_window_diffusion
name: window_window_diffusion
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none, position, distractor, swap]
methods: [vls]
policies: [diffusion]
episodes: 10
seed: 1000
overrides: ["steering.guidance_window=[0.5, 1.0]", "steering.fk_window=[0.5, 1.0]"]
