# Stage 1: Make progress from the current position toward keypoint 13, normalized by the start distance.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    goal = keypoints[13]
    start_dist = torch.norm(action_sequence[:, 0] - goal, dim=-1) + 0.01
    dists = torch.norm(action_sequence - goal, dim=-1)
    progress = dists / start_dist[:, None]
    reward = -torch.mean(progress ** 2, dim=1) - torch.amin(dists, dim=1)
    return reward.mean()
