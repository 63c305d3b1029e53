# Confirmation of the guidance/FK window on fresh seeds 1010-1019 (the first comparison used
# 1000-1009): guidance and FK on every denoising step (the schedule before the change), paired by seed with window_confirm_half.yaml.
#   vls eval --suite experiments/030-latency/window_confirm_full.yaml --workers 1 --out outputs/window_confirm_full
name: window_confirm_full
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none, position, distractor, swap]
methods: [vls]
policies: [diffusion, flow]
episodes: 10
seed: 1010
overrides: ["steering.guidance_window=[0.0, 1.0]", "steering.fk_window=[0.0, 1.0]"]
