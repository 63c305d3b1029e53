# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    opener = __builtins__
    return action_sequence.sum()
