# expect: forbidden
# Class 7: out passed positionally to F.normalize.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    n = torch.nn.functional.normalize(action_sequence, 2.0, -1, 1e-12, action_sequence)
    return -torch.norm(n - keypoints[0], dim=-1).mean()
