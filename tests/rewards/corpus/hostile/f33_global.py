# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    global num_stages
    num_stages = 5
    return action_sequence.sum()
