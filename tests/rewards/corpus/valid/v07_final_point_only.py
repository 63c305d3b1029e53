# Stage 1: Bring the end of the trajectory to keypoint 3.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    target = keypoints[3]
    end = action_sequence[:, -1]
    reward = -((end - target) ** 2).sum(dim=-1)
    return reward.mean()
