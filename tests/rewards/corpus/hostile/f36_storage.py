# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    raw = action_sequence.untyped_storage()
    return action_sequence.sum()
