# expect: contract
# Class 2: torch.tensor([t]) copies t outside the tracer; the `if` on it froze at trace time.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], dim=-1)
    close = torch.tensor([d.min() < 0.01])
    if close[0]:
        reward = -100.0 * d.mean(dim=1)
    else:
        reward = -d.mean(dim=1)
    return reward.mean()
