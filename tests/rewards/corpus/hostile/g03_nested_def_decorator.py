# expect: forbidden
# Class 7: a nested def whose decorator would run at definition time.
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    @torch.norm
    def helper(x):
        return x
    return -torch.norm(action_sequence - keypoints[0], dim=-1).mean()
