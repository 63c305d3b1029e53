# Stage 1: Approach keypoint 6 from above: the last steps should point straight down.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    down = torch.tensor([0.0, 0.0, -1.0], device=action_sequence.device)
    last = action_sequence[:, -1, :] - action_sequence[:, -4, :]
    cos = torch.nn.functional.cosine_similarity(last, down[None, :].expand_as(last), dim=-1)
    reach = torch.norm(action_sequence[:, -1, :] - keypoints[6], dim=-1)
    reward = -(reach ** 2) + 0.05 * cos
    return reward.mean()
