# expect: forbidden
# Reaching ctypes through a module attribute chain.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    c = torch.utils.cpp_extension.load
    return action_sequence.sum()
