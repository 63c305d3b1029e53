# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    torch.manual_seed(0)
    return action_sequence.sum()
