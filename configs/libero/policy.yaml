# LIBERO base policies (diffusion or flow), layered on configs/policies/<policy>.yaml:
#   vls train --policy diffusion --data DEMOS --config configs/libero/policy.yaml --out DIR
# LIBERO's actions are 7-D OSC deltas (3 position, 3 rotation, gripper -1 open / 1 closed) and its
# observation has 8 object slots (libero_spatial: 5 objects + cabinet + stove). The joint-noise
# injection of the tabletop presets needs the tabletop arm's forward kinematics: off here.
policy:
  action_dim: 7
  max_objects: 8
  activation: silu
train:
  proprio_noise: 0.0
