# issue 6: base vs full VLS with the bundled flow-matching policies (flow_touch_cube,
# flow_place_cube) on both tasks, in distribution and under `position`, on the seeds of the
# diffusion tables (1000+), tabletop preset (task-space guidance; M = 1 MCMC update for flow),
# joint-speed limit on, mock VLM.
#   vls eval --suite experiments/009-flow-policies/flow_main.yaml --workers 2 --out outputs/steering_eval/flow_main
name: flow_main
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none, position]
methods: [base, vls]
policies: [flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0.1"]
