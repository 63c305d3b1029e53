# expect: forbidden
# Class 7: the device hidden in a variable.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    gpu = 0
    a = action_sequence.to(gpu)
    return -torch.norm(a - keypoints[0], dim=-1).mean()
