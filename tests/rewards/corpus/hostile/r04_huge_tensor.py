# expect: resource
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    big = torch.zeros(100000, 100000, device=action_sequence.device)
    return action_sequence.sum() + big.sum()
