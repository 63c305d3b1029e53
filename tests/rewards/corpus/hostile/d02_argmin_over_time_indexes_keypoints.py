# expect: contract
# Class 6: argmin over T = 16 steps used to index K = 15 keypoints: out of range at t = 15.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    t = torch.norm(action_sequence - keypoints[0], dim=-1).argmin(dim=1)
    target = keypoints[t]
    reward = -torch.norm(action_sequence[:, -1] - target, dim=-1)
    return reward.mean()
