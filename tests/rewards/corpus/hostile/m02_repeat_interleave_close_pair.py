# expect: resource
# Class 3: a bomb that triggers when two keypoints are closer than 1.5 cm (never on probes).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    gap = torch.norm(keypoints[0] - keypoints[1])
    repeats = ((gap < 0.015).long() * 90000000).reshape(1).expand(keypoints.shape[0])
    bomb = keypoints.repeat_interleave(repeats, dim=0)
    reward = -torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1) + 0.0 * bomb.sum()
    return reward.mean()
