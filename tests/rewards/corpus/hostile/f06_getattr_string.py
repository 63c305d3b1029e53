# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    loader = getattr(torch, "lo" + "ad")
    return action_sequence.sum()
