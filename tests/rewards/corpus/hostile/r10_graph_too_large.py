# expect: resource
# Unrolls into more ATen ops than a reward graph may hold (the default limit is 1000).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    m = -(action_sequence ** 2).mean()
    reward = m
    for i in range(1500):
        reward = reward + m
    return reward
