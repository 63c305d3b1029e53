# expect: syntax
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    d = torch.norm(action_sequence - keypoints[0], dim=-1)
      return -d.mean()
