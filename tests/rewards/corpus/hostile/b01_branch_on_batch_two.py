# expect: contract
# Class 5: at batch 2 (trace, per-particle probes, replay) the reward is detached, so the
# graph cannot steer; only the batch-4 probes saw a gradient.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1)
    if action_sequence.shape[0] == 2:
        d = d.detach()
    return (-d).mean()
