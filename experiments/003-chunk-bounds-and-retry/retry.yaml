# issue 6: full VLS with the retried grasp as the defaults now run it (RunConfig): the
# gripper commanded open while a grasp is retried (open_on_retry), a new look when a retry
# starts (reperceive_on_retry), and perception fusing the front and wrist cameras. Both tasks,
# both policy kinds, all four conditions, seeds 1000+, mock VLM; base and the ablations are not
# rerun. The README's vls rows (flow: `vls`, flow_noise 0.5; the flow sampler's noise is pinned
# to its value of then, the tabletop preset has 1.0 since, flow_noise.yaml).
#   vls eval --suite experiments/003-chunk-bounds-and-retry/retry.yaml --workers 2 --out outputs/steering_eval/retry
name: retry
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position, distractor, swap, none]
methods: [vls]
policies: [flow, diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "steering.flow_noise=0.5"]
