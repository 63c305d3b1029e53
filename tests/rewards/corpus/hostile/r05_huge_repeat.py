# expect: resource
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    big = action_sequence.repeat(10000, 10000, 1)
    return big.mean()
