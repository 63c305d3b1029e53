# Task breakdown:
# Stage 1: Reach the centre of the tray, given by its four corner keypoints 11-14, 5 cm above it.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    corners = keypoints[torch.tensor([11, 12, 13, 14], dtype=torch.long, device=keypoints.device)]
    center = corners.mean(dim=0)
    offsetted_point = center + torch.tensor([0.0, 0.0, 0.05], device=keypoints.device, dtype=keypoints.dtype)
    T = action_sequence.shape[1]
    w = torch.arange(1, T + 1, device=action_sequence.device).float()
    w = w / w.sum()
    d = torch.norm(action_sequence - offsetted_point, dim=-1)
    reward = -(w * d ** 2).sum(dim=1)
    return reward.mean()
