# expect: contract
# The clamp is saturated everywhere in the workspace: zero gradient.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], dim=-1)
    return -torch.clamp(d, min=5.0).mean()
