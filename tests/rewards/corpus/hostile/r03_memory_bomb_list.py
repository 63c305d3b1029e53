# expect: resource
# A list of 10^10 Python ints: stopped by the address-space limit.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    n = 100000
    big = [0] * (n * n)
    return action_sequence.sum()
