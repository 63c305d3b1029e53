# expect: resource
# 10^8 interpreter iterations: stopped by the CPU-time limit.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    x = 0
    for i in range(10000):
        for j in range(10000):
            x = x + 1
    return action_sequence.sum() * x
