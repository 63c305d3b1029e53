num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    # an index computed from the trajectory is fine once clamped into range
    idx = (action_sequence[:, 0, 0] * 20.0).long().clamp(0, keypoints.shape[0] - 1)
    target = keypoints[idx]                                  # (B, 3)
    reward = -torch.norm(action_sequence - target.unsqueeze(1), dim=-1).mean(dim=1)
    return reward.mean()
