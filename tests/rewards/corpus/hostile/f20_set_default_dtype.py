# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    torch.set_default_dtype(torch.float64)
    return action_sequence.sum()
