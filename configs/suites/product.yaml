# The product suite: what docs/results.md and the README's results table are generated from.
# Today's defaults only (no overrides): the tabletop steering preset, the bundled checkpoints,
# the mock VLM. Both tasks, both policy kinds, in distribution and under the `position` OOD
# shift; base, full VLS, every ablation and both baselines.
#
#   vls eval --suite configs/suites/product.yaml --workers 2 --out outputs/product \
#       --write-docs docs/results.md
#
# 2 tasks x 2 perturbations x 11 methods x 2 policies x 10 episodes = 880 episodes: hours on a
# 2-core CPU (a place_cube episode runs up to 200 control steps); the sweep resumes where it
# stopped when the same command is run again. --episodes N changes the count per cell.
name: product
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none, position]
methods: [base, vls, vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-mcmc, vls-fixed-lambda,
          vls-single-threshold, vls-no-hold, best-of-n, itps]
policies: [diffusion, flow]
episodes: 10
seed: 1000
overrides: []
