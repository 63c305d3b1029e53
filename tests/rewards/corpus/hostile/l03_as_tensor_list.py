# expect: contract
# Class 2: torch.as_tensor of a list of tensor elements.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1)
    w = torch.as_tensor([d[0], d[-1]])
    reward = -d * w.sum()
    return reward.mean()
