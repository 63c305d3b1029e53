# expect: resource
# A long loop of tensor ops: too slow to probe and far too large a graph.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    reward = action_sequence.sum() * 0.0
    for i in range(2000000):
        reward = reward + action_sequence.mean()
    return reward
