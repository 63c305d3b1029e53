num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    end = action_sequence[:, -1]                                       # (B, 3)
    nearest = keypoints[torch.cdist(end, keypoints).argmin(dim=-1)]    # (B, 3), always in range
    reward = -torch.norm(end - nearest - 0.05, dim=-1)
    return reward.mean()
