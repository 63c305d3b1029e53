# expect: contract
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    zero = (action_sequence - action_sequence).sum()
    return zero / zero
