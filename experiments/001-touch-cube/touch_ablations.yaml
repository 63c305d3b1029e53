# issue 6: every ablation and baseline on touch_cube, same scenes as touch_main.yaml.
name: touch_ablations
tasks:
  - {task: touch_cube, instructions: ["touch the red cube"]}
perturbations: [none, position, distractor, swap]
methods: [vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-mcmc, vls-fixed-lambda, vls-single-threshold, best-of-n, itps]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0", "steering.precondition=none"]
