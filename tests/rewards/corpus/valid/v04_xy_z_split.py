# Task breakdown:
# Stage 1: Hover 10 cm above the blue cube (keypoint 5), first aligning in xy, then descending.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    target_idx = torch.tensor([5], dtype=torch.long, device=keypoints.device)
    target = keypoints[target_idx][0]
    traj = action_sequence
    xy_dist = torch.norm(traj[..., :2] - target[:2], dim=-1)      # (B, T)
    z_dist = torch.abs(traj[..., 2] - (target[2] + 0.10))          # (B, T)
    T = traj.shape[1]
    ramp = torch.linspace(0.2, 1.0, T, device=traj.device)
    total = 2.0 * xy_dist + ramp * z_dist
    reward = -(total ** 2).mean(dim=1)
    return reward.mean()
