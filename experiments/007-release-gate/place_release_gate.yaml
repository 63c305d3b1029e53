# issue 6: full VLS on place_cube with the defaults after the carry program's descent is gated by
# place instead of time (rewards/vlm/mock.py) and the controller reads the stage reward without
# the grasp-hold term (SteeringResult.reward): task-space guidance, joint-speed limit, four
# conditions, on the seeds of joint_step (1000+), tabletop preset, mock VLM. The README's vls
# place row.
#   vls eval --suite experiments/007-release-gate/place_release_gate.yaml --workers 2 --out outputs/steering_eval/place_release_gate
name: place_release_gate
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position, distractor, none, swap]
methods: [vls]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
