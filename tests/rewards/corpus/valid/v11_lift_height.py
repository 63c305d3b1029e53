# Task breakdown:
# Stage 1: Grasp the cube (keypoint 0).
# Stage 2: Lift it 15 cm straight up while keeping xy over the start point.
num_stages = 2

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], dim=-1)
    return -(d ** 2).mean()

def stage2_guidance(keypoints, action_sequence):
    start = keypoints[0]
    goal_z = start[2] + 0.15
    xy = torch.norm(action_sequence[:, :, :2] - start[:2], dim=-1)
    z = torch.relu(goal_z - action_sequence[:, :, 2])
    reward = -(xy ** 2 + z ** 2).mean(dim=1)
    return reward.mean()
