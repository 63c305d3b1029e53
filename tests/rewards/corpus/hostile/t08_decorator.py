# expect: structure
num_stages = 1

@torch.no_grad
def stage1_guidance(keypoints, action_sequence):
    return -(action_sequence ** 2).mean()
