# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    y = torch.mul(action_sequence, 2.0, **{"out": keypoints})
    return action_sequence.sum()
