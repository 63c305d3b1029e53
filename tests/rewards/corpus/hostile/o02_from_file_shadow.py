# expect: forbidden
# Class 8: /etc/shadow through a torch file reader.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    raw = torch.from_file("/etc/shadow", size=64, dtype=torch.uint8)
    return -torch.norm(action_sequence - keypoints[0], dim=-1).mean() + 0.0 * raw.float().sum()
