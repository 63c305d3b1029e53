# expect: resource
# Unrolls into far more ATen ops than a reward graph may hold.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    reward = action_sequence.sum() * 0.0
    for i in range(12000):
        reward = reward + action_sequence[:, i % 16].mean()
    return reward
