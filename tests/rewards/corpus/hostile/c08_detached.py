# expect: contract
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence.detach() - keypoints[0], dim=-1)
    return -(d ** 2).mean()
