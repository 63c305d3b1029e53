# issue 6: full VLS as the defaults run it after a reinforce on a reward drop stopped
# re-baselining the stage's progress (vls/controller.py). Both tasks, both policy kinds, all
# four conditions, seeds 1000+, mock VLM, the tabletop preset as it is (flow_noise 1.0). Pairs
# by seed with retry.yaml (diffusion) and flow_noise.yaml (flow).
#   vls eval --suite experiments/008-reinforce-and-distractor/defaults.yaml --workers 2 --out outputs/steering_eval/defaults
name: defaults
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position, distractor, swap, none]
methods: [vls]
policies: [flow, diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
