# Stage 1: Approach the closest of the plate keypoints 7..9 at the end of the chunk.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    plate = keypoints[7:10]                                 # (3, 3)
    end = action_sequence[:, -1, :]                         # (B, 3)
    d = torch.cdist(end, plate)                             # (B, 3)
    soft_min = -0.02 * torch.logsumexp(-d / 0.02, dim=-1)   # (B,)
    reward = -soft_min ** 2
    return reward.mean()
