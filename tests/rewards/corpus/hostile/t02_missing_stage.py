# expect: structure
# Declares two stages but defines one.
num_stages = 2

def stage1_guidance(keypoints, action_sequence):
    return -(action_sequence ** 2).mean()
