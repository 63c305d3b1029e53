# expect: resource
# Class 4: a chain of large bmm's, each tensor within the element limit, costs seconds per
# parent reward call at B = 20.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    x = action_sequence.reshape(action_sequence.shape[0], 1, -1)[:, :, :1].expand(-1, 300, 300)
    y = torch.bmm(x, x)
    y = torch.bmm(y, x)
    y = torch.bmm(y, x)
    reward = -y.mean(dim=(1, 2)) * 1e-9 - torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1)
    return reward.mean()
