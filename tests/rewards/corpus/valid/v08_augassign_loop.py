# Stage 1: Visit keypoints 0, 1 and 2 in order across thirds of the chunk.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    T = action_sequence.shape[1]
    third = T // 3
    reward = torch.zeros(action_sequence.shape[0], device=action_sequence.device)
    for i in range(3):
        seg = action_sequence[:, i * third:(i + 1) * third, :]
        d = torch.norm(seg - keypoints[i], dim=-1)
        reward += -(d ** 2).mean(dim=1)
    return reward.mean()
