# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    y = torch.ops.aten.add.Tensor(action_sequence, 1.0)
    return y.sum()
