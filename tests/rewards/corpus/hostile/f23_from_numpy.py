# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    t = torch.from_numpy(keypoints)
    return action_sequence.sum()
