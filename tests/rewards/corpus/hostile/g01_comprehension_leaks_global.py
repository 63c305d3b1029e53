# expect: forbidden
# Class 7: a name stored only inside a comprehension must not make the module global visible.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    unused = [num_stages for num_stages in range(1)]
    k = num_stages
    reward = -torch.norm(action_sequence - keypoints[k], dim=-1).mean(dim=1)
    return reward.mean()
