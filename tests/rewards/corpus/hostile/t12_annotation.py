# expect: structure
# Annotations are evaluated at definition time.
num_stages = 1

def stage1_guidance(keypoints, action_sequence: torch.load(0)):
    return -(action_sequence ** 2).mean()
