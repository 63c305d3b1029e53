# issue 6: flow_main.yaml under the two other perturbations: base vs full VLS with the bundled
# flow-matching policies on both tasks, under `distractor` and `swap`, same seeds (1000+),
# tabletop preset (task space, M = 1), joint-speed limit, release gate, mock VLM.
#   vls eval --suite experiments/009-flow-policies/flow_distractor_swap.yaml --workers 2 --out outputs/steering_eval/flow_distractor_swap
name: flow_distractor_swap
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [distractor, swap]
methods: [base, vls]
policies: [flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0.1"]
