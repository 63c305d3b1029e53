# issue 6, measured in the task world: base vs full VLS on place_cube (seeds 1000+), tabletop
# steering preset (with its grasp hold: vls/steering/grasp_hold.py), mock VLM (stage 1 grasp the
# cube: over its estimated centre, then down; stage 2 carry it over the plate's estimated centre
# and lower), policy = checkpoints/diffusion_place_cube
# (6000 steps, SiLU, trained on one-wrist-mode DART data; provenance.json has its data hash).
# Episodes run up to 200 control steps. Cells run in the order listed (perturbations, then
# methods), so a sweep cut short has the in-distribution and swap cells first.
#   vls eval --suite experiments/002-place-cube/place_main.yaml --workers 2 --out outputs/steering_eval/place_main
name: place_main
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [none, swap, position, distractor]
methods: [base, vls]
policies: [diffusion]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0", "steering.precondition=none"]
