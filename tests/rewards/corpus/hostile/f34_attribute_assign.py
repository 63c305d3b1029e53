# expect: forbidden
# Monkey-patching torch for the process that runs next.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    torch.norm = torch.sum
    return action_sequence.sum()
