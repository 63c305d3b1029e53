# expect: resource
# Class 1: one big power; the folded value has hundreds of digits.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    scale = 1 + 0 * (99999999 ** 64)
    reward = -torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1) * scale
    return reward.mean()
