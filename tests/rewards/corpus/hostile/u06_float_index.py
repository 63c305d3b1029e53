# expect: runtime
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    idx = torch.tensor([0.5], device=keypoints.device)
    return -torch.norm(action_sequence - keypoints[idx][0], dim=-1).mean()
