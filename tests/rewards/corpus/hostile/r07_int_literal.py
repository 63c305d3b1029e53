# expect: resource
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    big = torch.zeros(1000000000000)
    return action_sequence.sum()
