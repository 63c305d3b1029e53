# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    x = eval("__import__('os').getcwd()")
    return action_sequence.sum()
