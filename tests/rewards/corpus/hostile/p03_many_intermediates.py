# expect: resource
# Class 4: a loop of moderately large intermediates, each under the per-tensor limit.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    big = action_sequence[:, :, :1].expand(-1, -1, 5000)
    acc = action_sequence.sum() * 0.0
    for i in range(12):
        acc = acc + torch.sin(big * (i + 1)).mean()
    reward = -torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1) + 0.0 * acc
    return reward.mean()
