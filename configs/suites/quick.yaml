# A few minutes on a 2-core CPU: does steering lift the frozen policy on the README's first task?
#   vls eval --suite configs/suites/quick.yaml --out outputs/eval_quick
name: quick
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [none, position]
methods: [base, vls]
policies: [diffusion]
episodes: 5
seed: 0
overrides: []
