# expect: contract
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    return -(action_sequence ** 2).mean() / 0.0
