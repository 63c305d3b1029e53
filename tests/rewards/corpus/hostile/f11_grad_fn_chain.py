# expect: forbidden
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    y = action_sequence * 2
    node = y.grad_fn.next_functions
    return y.sum()
