num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    T = action_sequence.shape[1]
    weights = [1.0 + t / T for t in range(T)]
    pairs = [(i, j) for i in range(2) for j in range(i, 3)]
    w = torch.tensor(weights, device=action_sequence.device)
    d = torch.stack([torch.norm(action_sequence - keypoints[j], dim=-1) for i, j in pairs])
    reward = -(d.mean(dim=0) * w).sum(dim=1)
    return reward.mean()
