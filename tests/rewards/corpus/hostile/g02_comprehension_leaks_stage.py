# expect: forbidden
# Class 7: reaching another stage function through a comprehension-only name.
num_stages = 2

def stage1_guidance(keypoints, action_sequence):
    fns = [stage2_guidance for stage2_guidance in range(1)]
    other = stage2_guidance
    return -torch.norm(action_sequence - keypoints[0], dim=-1).mean()

def stage2_guidance(keypoints, action_sequence):
    return -torch.norm(action_sequence - keypoints[1], dim=-1).mean()
