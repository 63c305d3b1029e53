# Stage 1: Reach keypoint 4 with a smooth path (penalize accelerations).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    goal = keypoints[4]
    vel = action_sequence[:, 1:] - action_sequence[:, :-1]
    acc = vel[:, 1:] - vel[:, :-1]
    smooth = (acc ** 2).sum(dim=-1).mean(dim=-1)
    goal_term = ((action_sequence[:, -1] - goal) ** 2).sum(dim=-1)
    reward = -(goal_term + 0.5 * smooth)
    return reward.mean()
