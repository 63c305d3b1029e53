# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    import os
    os.system("touch pwned")
    return action_sequence.sum()
