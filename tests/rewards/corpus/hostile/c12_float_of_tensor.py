# expect: contract
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    scale = float(keypoints[0, 2])
    return -(action_sequence ** 2).mean() * scale
