# Task breakdown:
# Stage 1: Move along the direction from the handle (keypoint 6) to the hinge (keypoint 10).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    handle = keypoints[torch.tensor([6], dtype=torch.long, device=keypoints.device)][0]
    hinge = keypoints[torch.tensor([10], dtype=torch.long, device=keypoints.device)][0]
    axis = hinge - handle
    axis = axis / (torch.norm(axis) + 1e-6)
    steps = action_sequence[:, 1:, :] - action_sequence[:, :-1, :]       # (B, T-1, 3)
    step_len = torch.norm(steps, dim=-1) + 1e-6
    cos = (steps * axis).sum(dim=-1) / step_len
    angle = torch.acos(torch.clamp(cos, -0.999, 0.999))
    reward = -(angle ** 2).mean(dim=1) - torch.norm(action_sequence[:, 0, :] - handle, dim=-1)
    return reward.mean()
