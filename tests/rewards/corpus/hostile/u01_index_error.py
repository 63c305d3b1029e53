# expect: runtime
# Keypoint 20 does not exist in a scene with 15 keypoints.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    target = keypoints[20]
    return -torch.norm(action_sequence - target, dim=-1).mean()
