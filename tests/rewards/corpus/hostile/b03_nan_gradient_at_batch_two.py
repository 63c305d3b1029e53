# expect: contract
# Class 5: finite everywhere except at batch 2, where the gradient is NaN (sqrt at 0).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1)
    if action_sequence.shape[0] == 2:
        d = d + torch.sqrt(d - d)
    return (-d).mean()
