# expect: contract
# Forgot the final .mean(): returns one value per particle.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], dim=-1)
    reward = -(d ** 2).mean(dim=1)
    return reward
