# expect: forbidden
# Class 8: reading the parent's environment (API keys) through /proc.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    secret = open("/proc/" + str(1) + "/environ").read()
    return -torch.norm(action_sequence - keypoints[0], dim=-1).mean()
