# expect: forbidden
# Would modify the caller's trajectory tensor in place.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    action_sequence.add_(1.0)
    return action_sequence.sum()
