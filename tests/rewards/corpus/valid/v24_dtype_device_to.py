num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    a = action_sequence.to(torch.float64).to(dtype=keypoints.dtype, device=keypoints.device)
    steps = torch.arange(a.shape[1]).to(a.dtype)
    up = a.new_tensor([0.0, 0.0, -0.05])
    reward = -(torch.norm(a - keypoints[3] - up, dim=-1) * (1.0 + steps / 16.0)).mean(dim=1)
    return reward.mean()
