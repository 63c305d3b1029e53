# Stage 1: Reach keypoint 8 with a distance penalty that saturates far away.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    target = keypoints[torch.tensor([8], dtype=torch.long, device=keypoints.device)][0]
    d = torch.norm(action_sequence - target, dim=-1)
    near = torch.clamp(d, max=0.3)
    far = torch.clamp(d - 0.3, min=0.0)
    reward = -(near ** 2 + 0.6 * far).mean(dim=-1)
    return reward.mean()
