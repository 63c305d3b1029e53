# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    g = globals()
    return action_sequence.sum()
