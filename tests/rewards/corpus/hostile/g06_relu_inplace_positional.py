# expect: forbidden
# Class 7: inplace=True passed positionally to F.relu modifies the input.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    r = torch.nn.functional.relu(action_sequence, True)
    return -torch.norm(r - keypoints[0], dim=-1).mean()
