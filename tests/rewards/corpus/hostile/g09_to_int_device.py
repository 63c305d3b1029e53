# expect: forbidden
# Class 7: .to(0) moves to cuda:0.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    a = action_sequence.to(0)
    return -torch.norm(a - keypoints[0], dim=-1).mean()
