# expect: contract
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    noise = torch.rand(1, device=action_sequence.device)
    return -(action_sequence ** 2).mean() + noise.sum()
