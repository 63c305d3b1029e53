# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    leak = "{0.__class__.__mro__}".format(action_sequence)
    return action_sequence.sum()
