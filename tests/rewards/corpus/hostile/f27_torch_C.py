# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    lib = torch._C
    return action_sequence.sum()
