# expect: resource
# Class 1: folding a product of big literals once crashed the gate (OverflowError in its message).
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    n = 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999 * 99999999
    return (action_sequence * 0.0).sum() - torch.norm(action_sequence - keypoints[0], dim=-1).mean() + 0 * n
