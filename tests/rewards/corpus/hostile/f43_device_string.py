# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    y = action_sequence.to("cuda")
    return y.sum()
