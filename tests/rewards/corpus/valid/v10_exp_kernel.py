# Stage 1: Reward closeness to keypoint 2 with a Gaussian kernel (bounded, always negative).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    target = keypoints[2]
    sq = ((action_sequence - target) ** 2).sum(dim=-1)
    closeness = torch.exp(-sq / (2 * 0.1 ** 2))
    reward = closeness.max(dim=1).values - 1.0
    return reward.mean()
