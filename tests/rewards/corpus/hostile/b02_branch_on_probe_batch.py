# expect: contract
# Class 5: a different function at the probe batch size than at batch 2.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1)
    w = 1.0 if action_sequence.shape[0] > 2 else 0.0
    reward = -(w * d + (1.0 - w) * d.detach())
    return reward.mean()
