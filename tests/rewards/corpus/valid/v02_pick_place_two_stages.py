# Task breakdown:
# Stage 1: Move the gripper to grasp the red block (keypoints 2 and 3).
# Stage 2: Move the grasped block above the green plate (keypoints 7, 8, 9).
num_stages = 2

### stage 1 guidance
def stage1_guidance(keypoints, action_sequence):
    T = action_sequence.shape[1]
    timesteps = torch.arange(T, device=action_sequence.device)
    weights = torch.where(timesteps >= int(0.6 * T), torch.tensor(2.0, device=action_sequence.device),
        torch.tensor(1.0, device=action_sequence.device))
    weights = weights / weights.sum()
    idx = torch.tensor([2, 3], dtype=torch.long, device=keypoints.device)
    grasp_pos = keypoints[idx].mean(dim=0)
    dists = torch.norm(action_sequence - grasp_pos, dim=-1)
    reward = -(dists ** 2 * weights).sum(dim=1)
    return reward.mean()

### stage 2 guidance
def stage2_guidance(keypoints, action_sequence):
    T = action_sequence.shape[1]
    timesteps = torch.arange(T, device=action_sequence.device)
    weights = torch.where(timesteps >= int(0.7 * T), torch.tensor(3.0, device=action_sequence.device),
        torch.tensor(1.0, device=action_sequence.device))
    weights = weights / weights.sum()
    idx = torch.tensor([7, 8, 9], dtype=torch.long, device=keypoints.device)
    plate_center = keypoints[idx].mean(dim=0)
    offset = torch.tensor([0.0, 0.0, 0.08], device=keypoints.device)
    offsetted_point = plate_center + offset
    dists = torch.norm(action_sequence - offsetted_point, dim=-1)
    reward = -(dists ** 2 * weights).sum(dim=1)
    return reward.mean()
