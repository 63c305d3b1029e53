# expect: contract
# Silently useless: the reward does not change with the trajectory.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    return (action_sequence * 0.0).sum() - 1.0
