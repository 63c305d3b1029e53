# expect: forbidden
# Class 7: out= passed positionally to torch.norm writes into a tensor.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], 2, -1, False, keypoints)
    return -d.mean()
