# expect: structure
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    reward = -(action_sequence ** 2).mean()
