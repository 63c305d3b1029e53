# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    arr = action_sequence.detach().numpy()
    return action_sequence.sum()
