# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    data = torch.from_file(keypoints, True, 10)
    return action_sequence.sum()
