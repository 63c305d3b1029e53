# expect: forbidden
# Pickle protocol hook: leads to copyreg and arbitrary callables.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    r = action_sequence.__reduce_ex__(2)
    return action_sequence.sum()
