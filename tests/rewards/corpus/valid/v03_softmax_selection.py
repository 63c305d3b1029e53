# Task breakdown:
# Stage 1: Touch whichever of the two cubes (keypoints 1 and 4) the trajectory is already heading to.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    """Soft choice between two candidate targets, sharpened by a temperature."""
    candidates = keypoints[torch.tensor([1, 4], dtype=torch.long, device=keypoints.device)]  # (2, 3)
    final = action_sequence[:, -1, :]                                     # (B, 3)
    d = torch.norm(final[:, None, :] - candidates[None, :, :], dim=-1)    # (B, 2)
    w = torch.softmax(-d / 0.05, dim=-1)                                  # (B, 2)
    reward = -(w * d ** 2).sum(dim=-1)
    return reward.mean()
