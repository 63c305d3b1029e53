# expect: resource
# Class 3/6: boolean-mask indexing makes a size that depends on the data (and the batched and
# vmap replays disagreed on it).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    near = keypoints[keypoints[:, 2] < 0.2]
    d = torch.cdist(action_sequence[:, -1], near).min(dim=-1).values
    return (-d).mean()
