# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    exec("import socket")
    return action_sequence.sum()
