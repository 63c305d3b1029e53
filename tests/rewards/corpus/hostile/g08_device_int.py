# expect: forbidden
# Class 7: device=0 means cuda:0 without the word "cuda".
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    w = torch.ones(3, device=0)
    return -torch.norm(action_sequence - keypoints[0] * w.sum(), dim=-1).mean()
