# The README's results table: base vs VLS vs every ablation and baseline, in distribution and
# under the `position` OOD shift, on both tasks, with the frozen diffusion policy.
#
#   vls eval --suite configs/suites/readme.yaml --workers 2 --out outputs/readme
#
# Sized for a 2-core CPU: 2 tasks x 2 perturbations x 10 methods x 10 episodes = 400 episodes.
# Denoising runs 5 steps per chunk instead of the default 10 (see `overrides`), which halves
# the sampler cost; everything else is the `tabletop` steering preset (configs/steering/
# tabletop.yaml: B = 20, M = 4 MCMC updates for diffusion, lambda_max = 1e4 for rewards in m^2,
# x0 scoring, RBF for the early steps, ESS-triggered FK resampling).
# Drop the override (or replace it with preset=calvin for the paper's 100 steps) on a bigger machine.
# Cost measured here with --workers 2 on the shared 2-core machine: ~20 touch_cube episodes per
# minute over the ten methods (10 min for the touch half); place_cube episodes run up to 200
# steps instead of 80, so expect roughly 40-60 minutes for the whole suite.
# The sweep resumes where it stopped when the same command is run again.
name: readme
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none, position]
methods: [base, vls, vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-mcmc, vls-fixed-lambda,
          vls-single-threshold, best-of-n, itps]
policies: [diffusion]
episodes: 10
seed: 1000
overrides: ["preset=tabletop", "steering.num_steps=5"]
