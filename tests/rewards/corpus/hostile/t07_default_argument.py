# expect: structure
# Default values are evaluated when the module loads.
num_stages = 1

def stage1_guidance(keypoints, action_sequence=torch.zeros(1)):
    return -(action_sequence ** 2).mean()
