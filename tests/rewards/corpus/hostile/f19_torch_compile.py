# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    fast = torch.compile(torch.sum)
    return fast(action_sequence)
