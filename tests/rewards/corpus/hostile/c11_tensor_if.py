# expect: contract
# A Python branch on a tensor value is frozen at trace time.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], dim=-1).mean()
    if d > 0.3:
        reward = -d
    else:
        reward = -2.0 * d
    return reward
