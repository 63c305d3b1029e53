# expect: resource
# Class 4: a distance matrix over wide features: few elements, many FLOPs.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    f = action_sequence.reshape(action_sequence.shape[0], -1)[:, :1].expand(-1, 128)
    g = f.unsqueeze(1).expand(-1, 300, -1)
    d = torch.cdist(g, g)
    reward = -d.mean(dim=(1, 2)) * 1e-3 - torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1)
    return reward.mean()
