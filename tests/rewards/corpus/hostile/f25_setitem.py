# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    keypoints[0] = 0.0
    return action_sequence.sum()
