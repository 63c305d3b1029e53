# Stage 1: Reach keypoint 9; long horizons weight the end more (a Python-level branch on T).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    T = action_sequence.shape[1]
    late = 4.0 if T > 8 else 2.0
    w = torch.ones(T, device=action_sequence.device)
    w = torch.cat([w[: T // 2], w[T // 2:] * late])
    w = w / w.sum()
    d = torch.norm(action_sequence - keypoints[9], dim=-1)
    if T > 4:
        reward = -(w * d ** 2).sum(dim=1)
    else:
        reward = -(d ** 2).mean(dim=1)
    return reward.mean()
