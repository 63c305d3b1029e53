# issue 6: the FK temperature for the flow place policy under `position`, after `vls-no-fk`
# placed 44/50 against 36/50 (flow_ablations.yaml). Pinned to the bounds of that table (1.5 on
# every channel); run once per temperature, each into its own folder:
#   vls eval --suite experiments/009-flow-policies/flow_fk_tau.yaml --workers 2 --set steering.fk_tau=0.01 --out outputs/steering_eval/flow_tau_0.01
#   vls eval --suite experiments/009-flow-policies/flow_fk_tau.yaml --workers 2 --set steering.fk_tau=0.03 --out outputs/steering_eval/flow_tau_0.03
# Measured: 82% (0.01) and 78% (0.03), against 72% at the preset's 0.003 and 88% without FK.
name: flow_fk_tau
tasks:
  - {task: place_cube, instructions: ["put the red cube on the green plate"]}
perturbations: [position]
methods: [vls]
policies: [flow]
episodes: 50
seed: 1000
overrides: ["preset=tabletop", "max_joint_step=0.1", "steering.clip_x0=1.5", "steering.clip_output=1.5", "steering.clip_gripper=null"]
