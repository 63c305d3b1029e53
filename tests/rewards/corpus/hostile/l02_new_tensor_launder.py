# expect: contract
# Class 2: x.new_tensor([...]) of tensor elements launders values the same way.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], dim=-1)
    frozen = action_sequence.new_tensor([d.mean()])
    reward = -d.mean(dim=1) * frozen
    return reward.mean()
