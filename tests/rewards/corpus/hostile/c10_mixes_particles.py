# expect: contract
# Softmax over the batch couples the particles.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1)
    w = torch.softmax(-d, dim=0)
    return -(w * d).sum()
