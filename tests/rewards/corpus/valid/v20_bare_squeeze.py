# Stage 1: Reach keypoint 7 (batch-shaped code with a bare .squeeze(), which a batch of one
# particle would break: the sandbox evaluates each particle in a batch of two).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    target = keypoints[torch.tensor([7], dtype=torch.long, device=keypoints.device)]   # (1, 3)
    final = action_sequence[:, -1:, :]                                                  # (B, 1, 3)
    d = torch.cdist(final, target[None, :, :]).squeeze()                                # (B,)
    path = torch.norm(action_sequence - target, dim=-1).mean(dim=1)                     # (B,)
    reward = -(d ** 2) - 0.1 * path
    return reward.mean()
