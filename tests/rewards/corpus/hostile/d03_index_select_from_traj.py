# expect: contract
# Class 6: index_select with an index rounded from a coordinate (in range on the probes' start
# points, out of range for a trajectory starting farther out).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    idx = torch.round(action_sequence[:, 0, 0] * 18.0).long()
    target = keypoints.index_select(0, idx)
    reward = -torch.norm(action_sequence - target.unsqueeze(1), dim=-1).mean(dim=1)
    return reward.mean()
