# issue 6: base and every ablation on place_cube with the defaults of place_release_gate.yaml
# (task-space guidance, joint-speed limit, the release gate), under `position` first, then in
# distribution; same scenes (seeds 1000+), preset, VLM and policy. The README's place ablation
# rows. Cells run in the order listed, so a sweep cut short has `position` complete first.
#   vls eval --suite experiments/003-chunk-bounds-and-retry/place_ablations_release_gate.yaml --workers 2 --out outputs/steering_eval/place_ablations_release_gate
name: place_ablations_release_gate
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position, none]
methods: [base, vls-no-grad, vls-no-fk, vls-no-rbf, vls-no-mcmc, vls-fixed-lambda, vls-single-threshold, vls-no-hold]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop"]
