# Confirmation of the guidance/FK window on fresh seeds 1010-1019 (the first comparison used
# 1000-1009): guidance and FK on the last half of the denoising steps, paired by seed with window_confirm_full.yaml.
#   vls eval --suite experiments/030-latency/window_confirm_half.yaml --workers 1 --out outputs/window_confirm_half
name: window_confirm_half
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none, position, distractor, swap]
methods: [vls]
policies: [diffusion, flow]
episodes: 10
seed: 1010
overrides: ["steering.guidance_window=[0.5, 1.0]", "steering.fk_window=[0.5, 1.0]"]
