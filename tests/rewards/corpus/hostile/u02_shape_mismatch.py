# expect: runtime
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = action_sequence - torch.zeros(5, device=action_sequence.device)
    return -(d ** 2).mean()
