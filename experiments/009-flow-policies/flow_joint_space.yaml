# issue 6: full VLS with the bundled flow-matching policies guided by the plain gradient
# (steering.precondition=none) on the cells of flow_main, to compare with its vls rows (the
# tabletop default, task-space guidance). Seeds 1000+, joint-speed limit on, mock VLM.
#   vls eval --suite experiments/009-flow-policies/flow_joint_space.yaml --workers 2 --out outputs/steering_eval/flow_joint_space
name: flow_joint_space
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none, position]
methods: [vls]
policies: [flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0.1", "steering.precondition=none"]
