# expect: contract
# Class 6: a gather index from the trajectory, in range on every probe, out of range elsewhere
# (CPU: raises, guidance off for the chunk; CUDA: device-side assert).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    idx = (action_sequence[:, :, 2].abs() * 10.0).long().clamp(max=40)
    z = keypoints[:, 2].unsqueeze(0).expand(action_sequence.shape[0], -1)
    picked = torch.gather(z, 1, idx)
    reward = -(action_sequence[:, :, 2] - picked).abs().mean(dim=1)
    return reward.mean()
