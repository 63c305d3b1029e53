# Stage 1: Move along +x of the table frame spanned by keypoints 11 -> 12 while staying near keypoint 11.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    axis = keypoints[12] - keypoints[11]
    axis = axis / torch.norm(axis)
    rel = action_sequence - keypoints[11]
    along = torch.einsum("btc,c->bt", rel, axis)
    across = torch.norm(rel - along[..., None] * axis, dim=-1)
    reward = along.mean(dim=1) * 0.1 - (across ** 2).mean(dim=1)
    return reward.mean()
