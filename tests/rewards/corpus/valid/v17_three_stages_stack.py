# Task breakdown:
# Stage 1: Reach the yellow block (keypoints 0, 1).
# Stage 2: Carry it 10 cm above the red block (keypoint 5).
# Stage 3: Lower it onto the red block.
num_stages = 3

def stage1_guidance(keypoints, action_sequence):
    target = torch.stack([keypoints[0], keypoints[1]]).mean(dim=0)
    d = torch.norm(action_sequence - target, dim=-1)
    return -(d ** 2).mean()

def stage2_guidance(keypoints, action_sequence):
    above = keypoints[5] + torch.tensor([0.0, 0.0, 0.10], device=keypoints.device)
    d = torch.norm(action_sequence[:, -4:] - above, dim=-1)
    return -(d ** 2).mean()

def stage3_guidance(keypoints, action_sequence):
    on_top = keypoints[5] + torch.tensor([0.0, 0.0, 0.05], device=keypoints.device)
    xy = torch.norm(action_sequence[..., :2] - on_top[:2], dim=-1)
    z = torch.abs(action_sequence[..., 2] - on_top[2])
    reward = -(xy + z).mean(dim=-1)
    return reward.mean()
