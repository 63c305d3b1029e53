# expect: resource
# Class 3: repeats computed from the keypoints (vmap does not batch them): zero on the probe
# scenes, attacker-chosen on real ones; the parent allocated before checking the shape.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    repeats = (torch.relu(keypoints[:, 2] - 0.5) * 1e9).long()
    bomb = keypoints.repeat_interleave(repeats, dim=0)
    reward = -torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1) + 0.0 * bomb.sum()
    return reward.mean()
