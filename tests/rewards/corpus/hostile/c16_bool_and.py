# expect: contract
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    near = action_sequence.mean() > 0.0 and keypoints.mean() > 0.0
    return -(action_sequence ** 2).mean() * (2.0 if near else 1.0)
