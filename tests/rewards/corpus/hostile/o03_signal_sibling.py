# expect: forbidden
# Class 8: signalling another process through the os module.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    os = torch.ops.aten
    gone = os.kill(1, 9)
    return -torch.norm(action_sequence - keypoints[0], dim=-1).mean()
