# issue 6: base, every ablation and the baselines on touch_cube with the defaults of
# touch_task_space_joint_step.yaml (task-space guidance, joint-speed limit); same scenes
# (seeds 1000+), preset, VLM and policy. The README's touch ablation rows. `position` first.
#   vls eval --suite experiments/001-touch-cube/touch_ablations_task_space.yaml --workers 2 --out outputs/steering_eval/touch_ablations_task_space
name: touch_ablations_task_space
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [position, none, distractor, swap]
methods: [base, vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-mcmc, vls-fixed-lambda, vls-single-threshold, best-of-n, itps]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
