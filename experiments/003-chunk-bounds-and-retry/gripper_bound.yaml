# issue 6: full VLS after the clip bounds split by channel (tabletop preset: clip_x0 / clip_output
# 2.0 on the arm joints, clip_gripper 1.0 on the gripper command), diffusion and flow policies,
# both tasks, all four conditions, on the seeds of the other tables (1000+), mock VLM. Base and
# best-of-n keep the plain clip (1.0) and are not rerun. The README's vls rows.
#   vls eval --suite experiments/003-chunk-bounds-and-retry/gripper_bound.yaml --workers 2 --out outputs/steering_eval/gripper_bound
name: gripper_bound
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position, distractor, none, swap]
methods: [vls]
policies: [diffusion, flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
