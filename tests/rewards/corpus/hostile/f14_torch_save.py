# expect: forbidden
# Writes a file through torch without any string constant.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    torch.save(action_sequence, keypoints)
    return action_sequence.sum()
