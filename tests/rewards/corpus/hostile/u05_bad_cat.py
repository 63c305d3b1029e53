# expect: runtime
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    both = torch.cat(action_sequence, keypoints)
    return both.sum()
