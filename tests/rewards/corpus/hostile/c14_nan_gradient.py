# expect: contract
# Finite value, NaN gradient: sqrt at exactly zero.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    start = action_sequence[:, 0, :]
    d = torch.sqrt(((start - start) ** 2).sum(dim=-1))
    return -(action_sequence ** 2).mean() - d.mean()
