# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    state = torch.load(keypoints)
    return action_sequence.sum()
