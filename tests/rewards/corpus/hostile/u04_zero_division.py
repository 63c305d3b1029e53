# expect: runtime
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    T = action_sequence.shape[1]
    step = 1 / (T - T)
    return -(action_sequence ** 2).mean() * step
