# expect: structure
def stage1_guidance(keypoints, action_sequence):
    return -(action_sequence ** 2).mean()
