# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    os = __import__("os")
    return action_sequence.sum()
