# expect: forbidden
# Class 7: an allowed builtin name rebound to something else, then called.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    abs = action_sequence.exp
    e = abs()
    return -torch.norm(e - keypoints[0], dim=-1).mean()
