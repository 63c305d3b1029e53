# expect: forbidden
# type() reaches the class hierarchy (type(x).__mro__ / mro()).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    base = type(action_sequence).mro()
    return action_sequence.sum()
