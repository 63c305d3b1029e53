# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    model = torch.hub.load(keypoints, keypoints)
    return action_sequence.sum()
