# expect: contract
# Class 1/6: an index taken from the trajectory, in range on the worker's scenes; the parent's
# replay on other particles once raised RuntimeError out of compile_program.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    idx = (action_sequence[:, 0, 0] * 20.0).long()
    target = keypoints[idx]
    reward = -torch.norm(action_sequence - target.unsqueeze(1), dim=-1).mean(dim=1)
    return reward.mean()
