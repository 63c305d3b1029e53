# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    f = lambda x: x.sum()
    return f(action_sequence)
