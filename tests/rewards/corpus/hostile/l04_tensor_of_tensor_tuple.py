# expect: contract
# Class 2: the values can hide in a tuple, or in nested lists.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1)
    w = torch.tensor([[1.0, 2.0], (d.max(), 0.0)])
    reward = -d * w.sum()
    return reward.mean()
